#include "amfce/viz/scene_renderer.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "amfce/mujoco/mjcf.hpp"

namespace amfce::viz {
namespace {

[[noreturn]] void throwMujocoError(const char* msg) { throw std::runtime_error(std::string("MuJoCo: ") + msg); }

/// MuJoCo reports errors through a global handler that exits by default; inside the renderer
/// they become exceptions (MuJoCo is built with unwind tables).
class ErrorGuard {
 public:
  ErrorGuard() : prev_(mju_user_error) { mju_user_error = &throwMujocoError; }
  ~ErrorGuard() { mju_user_error = prev_; }
  ErrorGuard(const ErrorGuard&) = delete;
  ErrorGuard& operator=(const ErrorGuard&) = delete;

 private:
  void (*prev_)(const char*);
};

/// Text about 1/24 of the frame height (readable in the strip's half-size tiles too).
int fontScale(int height) {
  if (height >= 1000) return mjFONTSCALE_300;
  if (height >= 800) return mjFONTSCALE_250;
  if (height >= 600) return mjFONTSCALE_200;
  if (height >= 400) return mjFONTSCALE_150;
  if (height >= 200) return mjFONTSCALE_100;
  return mjFONTSCALE_50;
}

}  // namespace

struct SceneRenderer::Impl {
  PlantParams p;
  mjModel* own = nullptr;            // native: the scene drawn; MuJoCo engine: the context's copy
  const mjModel* draw = nullptr;     // the model drawn (own, or the engine's)
  mjData* d = nullptr;               // the data drawn (the renderer's own)
  mjvScene scn;
  mjvCamera cam;
  mjvOption opt;
  mjrContext con;
  bool scene_made = false, context_made = false;
  int body = -1, tip = -1, stem = -1, crown_body = -1, crown_geom = -1, park = -1, blade = -1;
  CutState cut{};  // the kerf drawn (setCut)
  RenderSettings settings;
  bool close_up = false;  // View::Saw
  int qpos_vehicle = -1, dof_vehicle = -1, qpos_crown = -1, dof_crown = -1;
  bool released = false;
  double t_crown = 0.0;  // s, time the crown's fall has been advanced to
  std::vector<unsigned char> buf;

  ~Impl() {
    if (context_made) mjr_freeContext(&con);
    if (scene_made) mjv_freeScene(&scn);
    if (d != nullptr) mj_deleteData(d);
    if (own != nullptr) mj_deleteModel(own);
  }

  void findIds() {
    body = mj_name2id(draw, mjOBJ_BODY, mj::kVehicleBody);
    tip = mj_name2id(draw, mjOBJ_GEOM, mj::kSawTipGeom);
    stem = mj_name2id(draw, mjOBJ_GEOM, mj::kStemGeom);
    crown_body = mj_name2id(draw, mjOBJ_BODY, mj::kCrownBody);
    crown_geom = mj_name2id(draw, mjOBJ_GEOM, mj::kCrownGeom);
    park = mj_name2id(draw, mjOBJ_EQUALITY, mj::kCrownPark);
    blade = mj_name2id(draw, mjOBJ_GEOM, "blade");
    if (body < 0 || tip < 0) throw std::runtime_error("MuJoCo: the scene has no vehicle body or saw tip");
    qpos_vehicle = draw->jnt_qposadr[draw->body_jntadr[body]];
    dof_vehicle = draw->jnt_dofadr[draw->body_jntadr[body]];
    if (crown_body >= 0) {
      qpos_crown = draw->jnt_qposadr[draw->body_jntadr[crown_body]];
      dof_crown = draw->jnt_dofadr[draw->body_jntadr[crown_body]];
    }
  }

  /// The cut is through: as the MuJoCo engine does it (mujoco_engine.cpp), the stem becomes the
  /// stump below the kerf and the crown above it appears in place and is let go, tipped over
  /// along the feed by 0.3 rad/s (a straight stem would otherwise balance on its stump).
  void releaseCrown(const CutState& c) {
    released = true;
    t_crown = c.t_release;
    if (stem < 0 || crown_body < 0 || crown_geom < 0) return;
    const BranchParams& br = p.branch;
    const double rho = 0.5 * br.diameter, kerf = p.saw.kerf;
    const double z_cut_up = -c.z_cut;  // m, height of the kerf above the ground
    const double stump = std::max(z_cut_up - kerf, 1e-3);
    const double bottom = z_cut_up + 0.5 * kerf;
    const double L = std::max(br.height - bottom, 1e-3);
    own->geom_size[3 * stem + 1] = 0.5 * stump;
    own->geom_pos[3 * stem + 2] = 0.5 * stump;
    own->geom_rbound[stem] = std::sqrt(rho * rho + 0.25 * stump * stump);
    const double L0 = 2.0 * own->geom_size[3 * crown_geom + 1];
    const double mass = own->body_mass[crown_body] * L / L0;  // the same wood, shorter or longer
    own->body_mass[crown_body] = mass;
    own->body_inertia[3 * crown_body + 0] = own->body_inertia[3 * crown_body + 1] =
        mass * (3.0 * rho * rho + L * L) / 12.0;
    own->body_inertia[3 * crown_body + 2] = 0.5 * mass * rho * rho;
    own->geom_size[3 * crown_geom + 1] = 0.5 * L;
    own->geom_rbound[crown_geom] = std::sqrt(rho * rho + 0.25 * L * L);
    own->geom_contype[crown_geom] = mj::kBitCrown;
    own->geom_conaffinity[crown_geom] = mj::kBitStatic;
    own->geom_rgba[4 * crown_geom + 3] = 1.0f;
    if (park >= 0) own->eq_active[park] = 0;

    const Vec3 base_W = mj::toWorld(Vec3(br.base.x(), br.base.y(), 0.0));
    const Vec3 axis_W = Vec3::UnitZ().cross(mj::toWorld(c.feed_dir_E)).normalized();
    mjtNum* q = d->qpos + qpos_crown;
    q[0] = base_W.x();
    q[1] = base_W.y();
    q[2] = bottom + 0.5 * L;
    q[3] = 1.0;
    q[4] = q[5] = q[6] = 0.0;
    mjtNum* v = d->qvel + dof_crown;
    for (int k = 0; k < 3; ++k) {
      v[k] = 0.0;
      v[3 + k] = 0.3 * axis_W[k];  // rad/s (the crown's frame is the world's at release)
    }
  }

  /// Decorations drawn over the model's geoms (they take no part in the physics):
  /// - the blade, 2 mm thick in the model, as a 6 mm yellow disc of its radius with a dark hub,
  ///   so that it shows in a frame of the whole vehicle;
  /// - the kerf while the branch stands: the part of the cross-section the blade removed (from
  ///   its entry point along the feed, as deep as the cut) a little proud of the bark, 12 mm high
  ///   (the kerf itself is p.saw.kerf, 2 mm): a dark band in the bark around the drawn blade.
  void addDecorations() {
    auto add = [&](int type, const mjtNum size[3], const mjtNum pos[3], const mjtNum mat[9], const float rgba[4]) {
      if (scn.ngeom >= scn.maxgeom) return;
      mjvGeom* g = scn.geoms + scn.ngeom++;
      mjv_initGeom(g, type, size, pos, mat, rgba);
      g->category = mjCAT_DECOR;
      g->objtype = mjOBJ_UNKNOWN;
      g->objid = -1;
      g->emission = 0.25f;  // lit from within a little: the thin disc's self-shadowing is softened
    };
    if (blade >= 0) {
      const float yellow[4] = {1.0f, 0.82f, 0.1f, 1.0f}, dark[4] = {0.1f, 0.1f, 0.12f, 1.0f};
      // mjv_initGeom takes a model geom's sizes: a cylinder's radius and half-length.
      const mjtNum disc[3] = {p.saw.blade_radius, 0.003, 0.0};
      const mjtNum hub[3] = {0.25 * p.saw.blade_radius, 0.005, 0.0};
      add(mjGEOM_CYLINDER, disc, d->geom_xpos + 3 * blade, d->geom_xmat + 9 * blade, yellow);
      add(mjGEOM_CYLINDER, hub, d->geom_xpos + 3 * blade, d->geom_xmat + 9 * blade, dark);
    }
    if (cut.depth > 0.0 && !cut.branch_cut && p.branch.present) {
      // The removed segment of the cross-section in kSlices slices along the feed, each as wide
      // as the bark's chord at its far side (a little proud of it): a dark band on the bark.
      constexpr int kSlices = 10;
      const double rho = 0.5 * p.branch.diameter, depth = std::min(cut.depth, 2.0 * rho);
      Vec3 f_W = mj::toWorld(cut.feed_dir_E);
      f_W.z() = 0.0;  // the feed is horizontal (CutState); kept so if it were not
      if (f_W.norm() < 1e-9) return;
      f_W.normalize();
      const Vec3 up(0.0, 0.0, 1.0), across = up.cross(f_W);
      const Vec3 entry_W = mj::toWorld(cut.entry_point_E);
      const mjtNum mat[9] = {f_W.x(), across.x(), up.x(), f_W.y(), across.y(), up.y(), f_W.z(), across.z(), up.z()};
      const float kerf[4] = {0.06f, 0.04f, 0.02f, 1.0f};
      for (int k = 0; k < kSlices; ++k) {
        const double u0 = depth * k / kSlices, u1 = depth * (k + 1) / kSlices;  // m, from the entry
        const double u = u1 < rho ? u1 : (u0 > rho ? u0 : rho);  // the slice's widest place
        const double half_chord = std::sqrt(std::max(0.0, rho * rho - (u - rho) * (u - rho)));
        const Vec3 c_W = entry_W + 0.5 * (u0 + u1) * f_W;
        const mjtNum size[3] = {0.5 * (u1 - u0), 1.1 * half_chord + 0.0015, 0.006};
        const mjtNum pos[3] = {c_W.x(), c_W.y(), c_W.z()};
        add(mjGEOM_BOX, size, pos, mat, kerf);
      }
    }
  }

  void aimCamera() {
    for (int k = 0; k < 3; ++k)
      cam.lookat[k] = close_up ? d->geom_xpos[3 * tip + k] : 0.5 * (d->xpos[3 * body + k] + d->geom_xpos[3 * tip + k]);
    // The close-up: from the side, a little above the blade's plane, so that both the blade
    // and the kerf's ends at the bark show.
    cam.distance = close_up ? 0.35 : settings.distance;
    cam.elevation = close_up ? -14.0 : settings.elevation;
    // Across the feed once the blade has met the branch (the kerf's side faces the camera).
    const Vec3 f_W = mj::toWorld(cut.feed_dir_E);
    const double across_deg = std::atan2(f_W.y(), f_W.x()) * 180.0 / 3.14159265358979323846 + 90.0 + 15.0;
    cam.azimuth = close_up ? (cut.t_contact >= 0.0 ? across_deg : settings.azimuth + 20.0) : settings.azimuth;
  }
};

SceneRenderer::SceneRenderer(const PlantParams& p, const RenderSettings& s, const mjModel* engine_model)
    : impl_(std::make_unique<Impl>()), settings_(s) {
  ErrorGuard guard;
  Impl& I = *impl_;
  I.p = p;
  I.settings = s;
  if (engine_model != nullptr) {
    I.own = mj_copyModel(nullptr, engine_model);
    I.draw = engine_model;
  } else {
    mj::MjcfOptions o;
    o.render_width = s.width;
    o.render_height = s.height;
    I.own = mj::compileMjcf(mj::buildMjcf(p, o));
    I.draw = I.own;
    // Only the crown collides in the renderer's scene; the vehicle is posed, never integrated.
    const int vb = mj_name2id(I.own, mjOBJ_BODY, mj::kVehicleBody);
    for (int g = 0; g < I.own->ngeom; ++g)
      if (I.own->geom_bodyid[g] == vb) I.own->geom_contype[g] = I.own->geom_conaffinity[g] = 0;
  }
  I.own->vis.global.offwidth = std::max(I.own->vis.global.offwidth, s.width);
  I.own->vis.global.offheight = std::max(I.own->vis.global.offheight, s.height);
  I.own->vis.quality.shadowsize = s.shadow_size;
  I.own->vis.quality.offsamples = s.samples;
  I.d = mj_makeData(I.draw);
  I.findIds();
  mj_forward(I.draw, I.d);

  mjv_defaultCamera(&I.cam);
  mjv_defaultOption(&I.opt);
  mjv_defaultScene(&I.scn);
  mjr_defaultContext(&I.con);
  for (int g = 0; g < mjNGROUP; ++g) I.opt.sitegroup[g] = 0;  // sites are anchors, not parts
  mjv_makeScene(I.draw, &I.scn, 2000);
  I.scene_made = true;
  mjr_makeContext(I.own, &I.con, fontScale(s.height));
  I.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &I.con);
  if (I.con.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("MuJoCo: the OpenGL context has no offscreen framebuffer");
  if (I.con.offWidth < s.width || I.con.offHeight < s.height)
    throw std::runtime_error("MuJoCo: offscreen buffer " + std::to_string(I.con.offWidth) + "x" +
                             std::to_string(I.con.offHeight) + " smaller than the frame");
  I.cam.type = mjCAMERA_FREE;
  I.cam.distance = s.distance;
  I.cam.azimuth = s.azimuth;
  I.cam.elevation = s.elevation;
  I.buf.resize(static_cast<size_t>(3) * s.width * s.height);
}

SceneRenderer::~SceneRenderer() = default;

void SceneRenderer::pose(const PlantState& s, double t) {
  ErrorGuard guard;
  Impl& I = *impl_;
  if (I.draw != I.own) throw std::logic_error("SceneRenderer::pose: the scene is a MuJoCo engine's");
  if (s.cut.branch_cut && !I.released) I.releaseCrown(s.cut);
  if (I.released) {
    // The crown's fall, in MuJoCo's own steps (the vehicle's pose in between is irrelevant: it
    // collides with nothing here and is set below).
    const double h = I.own->opt.timestep;
    while (I.t_crown + h <= t + 1e-9) {
      mj_step(I.own, I.d);
      I.t_crown += h;
    }
  }
  const Vec3 p_W = mj::toWorld(s.body.p_EB_E);
  const Quat q_W = mj::toWorld(s.body.q_EB);
  mjtNum* q = I.d->qpos + I.qpos_vehicle;
  q[0] = p_W.x(); q[1] = p_W.y(); q[2] = p_W.z();
  q[3] = q_W.w(); q[4] = q_W.x(); q[5] = q_W.y(); q[6] = q_W.z();
  for (int k = 0; k < 6; ++k) I.d->qvel[I.dof_vehicle + k] = 0.0;
  mj_forward(I.own, I.d);
  I.aimCamera();
}

void SceneRenderer::setCut(const CutState& c) { impl_->cut = c; }

void SceneRenderer::setView(View v) {
  impl_->close_up = v == View::Saw;
  impl_->aimCamera();
}

void SceneRenderer::poseFrom(const mjData* src) {
  ErrorGuard guard;
  Impl& I = *impl_;
  mj_copyData(I.d, I.draw, src);
  I.aimCamera();
}

void SceneRenderer::render(std::vector<unsigned char>& rgb, const std::string& left, const std::string& right) {
  ErrorGuard guard;
  Impl& I = *impl_;
  const int w = settings_.width, h = settings_.height;
  const mjrRect vp{0, 0, w, h};
  mjv_updateScene(I.draw, I.d, &I.opt, nullptr, &I.cam, mjCAT_ALL, &I.scn);
  I.addDecorations();
  mjr_setBuffer(mjFB_OFFSCREEN, &I.con);
  mjr_render(vp, &I.scn, &I.con);
  if (!left.empty() || !right.empty())
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, vp, left.c_str(), right.c_str(), &I.con);
  mjr_readPixels(I.buf.data(), nullptr, vp, &I.con);
  rgb.resize(I.buf.size());
  const size_t row = static_cast<size_t>(3) * w;
  for (int y = 0; y < h; ++y)  // OpenGL's rows run bottom-up
    std::memcpy(rgb.data() + row * y, I.buf.data() + row * (h - 1 - y), row);
}

}  // namespace amfce::viz
