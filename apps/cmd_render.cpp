// amfce render: the mission flown in-process with the chosen engine and drawn offscreen by
// MuJoCo's renderer at every frame time (the log sink's rows are the frame clock).
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>

#include "commands.hpp"

#include "amfce/io/results.hpp"
#include "amfce/sim/simulation.hpp"

#if AMFCE_WITH_MUJOCO
#include "amfce/mujoco/mujoco_engine.hpp"
#include "amfce/viz/frame_output.hpp"
#include "amfce/viz/gl_context.hpp"
#include "amfce/viz/scene_renderer.hpp"
#endif

namespace amfce {
namespace {

namespace fs = std::filesystem;

constexpr int kUnavailable = 3;  // exit code: rendering cannot run on this machine

int fail(const std::vector<std::string>& errors, int code = 2) {
  for (const auto& e : errors) std::cerr << e << "\n";
  return code;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%g", v);
  return b;
}

/// The checks that need no setup: one line per problem.
std::vector<std::string> checkOptions(const RenderOptions& opt) {
  std::vector<std::string> e;
  if (const std::string err = checkEngineName(opt.engine); !err.empty()) e.push_back(err);
  if (!opt.out_given)
    e.push_back("error: --out: key 'out' is required: the directory for frames/, frames.csv and video.mp4");
  else if (opt.out.empty())
    e.push_back("error: --out: key 'out' = \"\": must name a directory");
  if (opt.camera != "vehicle" && opt.camera != "saw")
    e.push_back("error: --camera: key 'camera' = " + opt.camera + ": must be vehicle or saw");
  if (!(opt.fps >= 1.0 && opt.fps <= 240.0))
    e.push_back("error: --fps: key 'fps' = " + num(opt.fps) + ": must be in [1, 240]");
  for (const auto& [key, v] : {std::pair<const char*, int>{"width", opt.width}, {"height", opt.height}})
    if (v < 16 || v > 4096 || v % 2 != 0)
      e.push_back(std::string("error: --") + key + ": key '" + key + "' = " + std::to_string(v) +
                  ": must be an even number of pixels in [16, 4096]");
  if (!(opt.from >= 0.0 && std::isfinite(opt.from)))
    e.push_back("error: --from: key 'from' = " + num(opt.from) + ": must be a time >= 0 s");
  if (opt.to_given && !(opt.to > opt.from && opt.to <= 86400.0))
    e.push_back("error: --to: key 'to' = " + num(opt.to) + ": must be in (from, 86400] s, from = " + num(opt.from));
  if (!opt.strip.empty()) {
    const fs::path sp(opt.strip);
    std::string ext = sp.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::error_code ec;
    const fs::path parent = sp.parent_path().empty() ? fs::path(".") : sp.parent_path();
    if (ext != ".png")
      e.push_back("error: --strip: key 'strip' = " + opt.strip + ": must name a .png file");
    else if (!fs::is_directory(parent, ec))
      e.push_back("error: --strip: key 'strip' = " + opt.strip + ": directory " + parent.string() +
                  " does not exist");
  }
  return e;
}


#if AMFCE_WITH_MUJOCO

struct StripShot {
  StripShot(const char* l, double at, bool saw) : label(l), t(at), close_up(saw) {}
  const char* label;
  double t;  // s, first frame at or after it
  bool close_up;  // the saw's close-up (contact and cutting), else the whole vehicle
  bool taken = false;
  viz::Image image;
};

/// Thrown from inside the simulation loop when a frame cannot be written.
struct WriteError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Renders a frame at every log row inside the window; collects the strip's shots.
class RenderSink final : public LogSink {
 public:
  /// `expected_frames`: the frames the window should hold (for the progress line's estimate).
  RenderSink(Simulation& sim, const mj::MujocoEngine* mj_engine, viz::SceneRenderer& r, const RenderOptions& opt,
             const fs::path& frames_dir, viz::VideoEncoder* video, std::vector<StripShot>& shots, ProgressLine& progress,
             long expected_frames)
      : sim_(sim), mj_engine_(mj_engine), r_(r), opt_(opt), frames_dir_(frames_dir), video_(video), shots_(shots),
        progress_(progress), expected_frames_(expected_frames) {
    const auto& cols = logColumns();
    for (int i = 0; i < kLogColumns; ++i)
      if (std::string(cols[i]) == "phase") phase_col_ = i;
  }

  void row(const LogRow& row) override {
    const double t = row[0];
    const bool in_window = t >= opt_.from - 1e-9 && (!opt_.to_given || t <= opt_.to + 1e-9);
    bool shot_due = false;
    for (const auto& s : shots_) shot_due = shot_due || (!s.taken && t >= s.t - 1e-9);
    if (!in_window && !shot_due) return;
    const auto t0 = std::chrono::steady_clock::now();
    const PlantState& ps = sim_.engine().state();
    r_.setCut(ps.cut);
    if (mj_engine_ != nullptr)
      r_.poseFrom(mj_engine_->data());
    else
      r_.pose(ps, t);
    r_.setView(view_);
    const auto phase = static_cast<MissionPhase>(static_cast<int>(row[phase_col_]));
    for (auto& s : shots_) {
      if (s.taken || t < s.t - 1e-9) continue;
      char value[64];
      std::snprintf(value, sizeof(value), "t = %.2f s", t);
      s.image.width = r_.width();
      s.image.height = r_.height();
      r_.setView(s.close_up ? viz::SceneRenderer::View::Saw : viz::SceneRenderer::View::Vehicle);
      r_.render(s.image.rgb, s.label, value);
      r_.setView(view_);
      s.taken = true;
    }
    if (!in_window) return;
    char value[160];
    std::snprintf(value, sizeof(value), "%.2f s\n%s\n%s", t, missionPhaseName(phase), cutText(ps.cut).c_str());
    frame_.width = r_.width();
    frame_.height = r_.height();
    r_.render(frame_.rgb, "t\nphase\ncut", value);
    const auto t1 = std::chrono::steady_clock::now();
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d.png", frames_);
    if (std::string e = viz::writePng((frames_dir_ / name).string(), frame_); !e.empty()) throw WriteError(e);
    const auto t2 = std::chrono::steady_clock::now();
    if (video_ != nullptr)
      if (std::string e = video_->write(frame_.rgb); !e.empty()) throw WriteError(e);
    const auto t3 = std::chrono::steady_clock::now();
    render_s_ += std::chrono::duration<double>(t1 - t0).count();
    png_s_ += std::chrono::duration<double>(t2 - t1).count();
    video_s_ += std::chrono::duration<double>(t3 - t2).count();
    char line[96];
    std::snprintf(line, sizeof(line), "%d,%.4f,%s,%.4f\n", frames_, t, missionPhaseName(phase), ps.cut.depth);
    index_ += line;
    ++frames_;
    progress_.update(frames_, std::max<long>(expected_frames_, frames_));
  }

  int frames() const { return frames_; }
  const std::string& index() const { return index_; }
  double renderSeconds() const { return render_s_; }
  double pngSeconds() const { return png_s_; }
  double videoSeconds() const { return video_s_; }

 private:
  std::string cutText(const CutState& c) const {
    if (c.branch_cut) return "through";
    if (c.t_contact < 0.0) return "-";
    char b[64];
    std::snprintf(b, sizeof(b), "depth %.1f of %.1f mm", 1e3 * c.depth, 1e3 * sim_.engine().params().branch.diameter);
    return b;
  }

  Simulation& sim_;
  const mj::MujocoEngine* mj_engine_;
  viz::SceneRenderer& r_;
  const RenderOptions& opt_;
  viz::SceneRenderer::View view_ = opt_.camera == "saw" ? viz::SceneRenderer::View::Saw : viz::SceneRenderer::View::Vehicle;
  fs::path frames_dir_;
  viz::VideoEncoder* video_;
  std::vector<StripShot>& shots_;
  ProgressLine& progress_;
  long expected_frames_ = 0;
  int phase_col_ = 0;
  int frames_ = 0;
  viz::Image frame_;
  std::string index_ = "frame,t,phase,cut_depth\n";
  double render_s_ = 0.0, png_s_ = 0.0, video_s_ = 0.0;
};

#endif  // AMFCE_WITH_MUJOCO

}  // namespace

int cmdRender(SetupRequest& req, RenderOptions& opt) {
  req.default_scenario = "cut";
  std::vector<std::string> errors = checkOptions(opt);
  if (const std::string e = cmd_detail::checkOneController(opt.controller, "render"); !e.empty()) errors.push_back(e);
  Setup s;
  const auto setup_errors = resolveSetup(req, s);
  errors.insert(errors.end(), setup_errors.begin(), setup_errors.end());
  if (!errors.empty()) return fail(errors);
  const PlantParams truth = s.config.truth();

  // The strip's moments come from a first, unrendered flight of the same (deterministic) mission.
  struct Moment {
    const char* label;
    double t;  // s
    bool close_up;
  };
  std::vector<Moment> moments;
  if (!opt.strip.empty()) {
    auto controller = makeController(opt.controller, s.config);
    std::string engine_error;
    auto engine = makeEngine(opt.engine, truth, engine_error);
    if (!engine) return fail({engine_error});
    Simulation probe(s.config, truth, s.scenario.mission, *controller, std::move(engine));
    probe.run();
    const CutState& c = probe.engine().state().cut;
    if (!c.branch_cut)
      return fail({"error: --strip: scenario '" + s.scenario.name + "' does not cut the branch through, so it has "
                   "no contact and release to show"});
    // The contact and the cut half way through are seen close to the saw (blade and kerf).
    moments = {{"approach", std::max(0.0, c.t_contact - 3.5), false},
               {"contact", c.t_contact + 0.2, true},
               {"cutting", 0.5 * (c.t_contact + c.t_release), true},
               {"release", c.t_release + 1.2, false}};
    if (opt.to_given && opt.to < moments.back().t)
      return fail({"error: --to: key 'to' = " + num(opt.to) + ": --strip needs the mission up to " +
                   num(moments.back().t) + " s (release + 1.2 s)"});
  }

  const std::string dir = opt.out;
  const fs::path created = firstMissingDir(dir);
  OutputLock out_lock;  // held until the results are written: a second writer is refused
  if (const std::string e = prepareOutputDir(dir, opt.force, &out_lock); !e.empty()) return fail({"error: --out: " + e});
  {
    // Frames are written into the directory itself (not published as one set like run's).
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return fail({"error: --out: cannot create output directory '" + dir + "': " + ec.message()});
  }
  const fs::path stage = fs::path(dir) / (".render-partial." + std::to_string(::getpid()));
  const std::string strip_tmp = opt.strip + ".tmp." + std::to_string(::getpid());
  auto cleanUp = [&] {
    std::error_code ec;
    fs::remove_all(stage, ec);
    if (!opt.strip.empty()) fs::remove(strip_tmp, ec);
    out_lock.release();  // its file first, so that the directories this run made can go if empty
    removeCreatedIfEmpty(dir, created.string());
  };
#if !AMFCE_WITH_MUJOCO
  cleanUp();
  return fail({"error: render: this build has no MuJoCo renderer (configured with AMFCE_WITH_MUJOCO=OFF)"},
              kUnavailable);
#else
  std::vector<StripShot> shots;
  for (const auto& m : moments) shots.emplace_back(m.label, m.t, m.close_up);
  // What the machine must offer (checked after the output directory, so that bad input is
  // reported as such on any machine): ffmpeg (unless --no-video) and an OpenGL context.
  std::string ffmpeg;
  if (!opt.no_video) {
    ffmpeg = viz::findOnPath("ffmpeg");
    if (ffmpeg.empty()) {
      cleanUp();
      return fail({"error: render: ffmpeg not found on PATH (Debian package ffmpeg); --no-video writes the PNG "
                   "frames only"},
                  kUnavailable);
    }
  }
  std::string gl_error;
  const auto gl = viz::GlContext::create(gl_error);
  if (!gl) {
    cleanUp();
    return fail({"error: render: " + gl_error}, kUnavailable);
  }

  std::error_code ec;
  fs::create_directories(stage / "frames", ec);
  if (ec) {
    cleanUp();
    return fail({"error: --out: cannot create " + (stage / "frames").string() + ": " + ec.message()});
  }
  for (const auto& w : s.warnings) std::cerr << w << "\n";

  int code = 0;
  try {
    Config cfg = s.config;
    cfg.simulation.log_rate = opt.fps;  // one log row per frame
    if (opt.to_given) cfg.simulation.duration_max = opt.to;
    auto controller = makeController(opt.controller, cfg);
    std::string engine_error;
    auto engine = makeEngine(opt.engine, truth, engine_error);
    if (!engine) {
      cleanUp();
      return fail({engine_error});
    }
    // The MuJoCo engine's own scene is drawn as it integrates it; the native engine's state poses
    // the renderer's copy of the same generated scene.
    const auto* mj_engine = dynamic_cast<const mj::MujocoEngine*>(engine.get());
    Simulation sim(cfg, truth, s.scenario.mission, *controller, std::move(engine));
    viz::RenderSettings rs;
    rs.width = opt.width;
    rs.height = opt.height;
    std::unique_ptr<viz::SceneRenderer> scene;
    try {
      scene = std::make_unique<viz::SceneRenderer>(truth, rs, mj_engine != nullptr ? mj_engine->model() : nullptr);
    } catch (const std::runtime_error& e) {  // the context cannot do what MuJoCo's renderer needs
      cleanUp();
      return fail({std::string("error: render: ") + e.what()}, kUnavailable);
    }
    viz::SceneRenderer& renderer = *scene;
    viz::VideoEncoder video;
    if (!opt.no_video)
      if (std::string e = video.start(ffmpeg, (stage / "video.mp4").string(), (stage / "ffmpeg.log").string(),
                                      opt.width, opt.height, opt.fps);
          !e.empty()) {
        cleanUp();
        return fail({"error: render: " + e}, kUnavailable);
      }
    // The frames expected: the window (to the planned end of the mission) at fps.
    const double end_s = opt.to_given ? opt.to : expectedMissionDuration(cfg, s.scenario.mission);
    const long expected = std::max(1L, static_cast<long>(std::floor((end_s - opt.from) * opt.fps)) + 1);
    ProgressLine line("render " + s.scenario.name, "frames", opt.quiet);
    RenderSink sink(sim, mj_engine, renderer, opt, stage / "frames", opt.no_video ? nullptr : &video, shots, line,
                    expected);
    sim.setLogSink(&sink);
    const auto wall0 = std::chrono::steady_clock::now();
    const RunMetrics m = sim.run();
    line.finish();
    const std::string video_error = opt.no_video ? "" : video.finish();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    if (!video_error.empty()) {
      cleanUp();
      return fail({"error: render: " + video_error});
    }
    if (sink.frames() == 0) {
      cleanUp();
      return fail({"error: --from: key 'from' = " + num(opt.from) + ": no frame in the window (the mission ended at " +
                   num(m.sim_time_s) + " s)"});
    }
    if (std::string e = writeFileAtomic((stage / "frames.csv").string(), sink.index()); !e.empty())
      throw WriteError(e);
    if (!shots.empty()) {
      std::vector<viz::Image> tiles;
      for (const auto& sh : shots) {
        if (!sh.taken) throw WriteError("the mission ended before the strip's " + std::string(sh.label) + " frame");
        tiles.push_back(sh.image);
      }
      if (std::string e = viz::writePng(strip_tmp, viz::tileRow(tiles, 2, 6), 9); !e.empty()) throw WriteError(e);
    }
    // Into place: the previous render's files go only now that the new ones are complete.
    fs::remove(stage / "ffmpeg.log", ec);
    // (A video of an earlier render goes too when this one has none: the directory holds one render.)
    for (const char* name : {"frames", "frames.csv", "video.mp4"}) {
      const fs::path from = stage / name, to = fs::path(dir) / name;
      fs::remove_all(to, ec);
      if (!fs::exists(from, ec)) continue;
      fs::rename(from, to, ec);
      if (ec) throw WriteError("cannot rename into " + to.string() + ": " + ec.message());
    }
    if (!opt.strip.empty()) {
      fs::rename(strip_tmp, opt.strip, ec);
      if (ec) throw WriteError("cannot rename into " + opt.strip + ": " + ec.message());
    }
    fs::remove_all(stage, ec);

    // A window that ends the flight early (--to) is not a failed mission.
    const bool cut_short = opt.to_given && m.status == RunStatus::Failed && m.sim_time_s >= opt.to - 1e-6;
    code = (m.status == RunStatus::Completed || cut_short) ? 0 : 1;
    if (!opt.quiet) {
      const int n = sink.frames();
      std::printf("%-10s %-7s %d frames %dx%d at %g fps (%.1f s of flight), mission %s\n", s.scenario.name.c_str(),
                  opt.engine.c_str(), n, opt.width, opt.height, opt.fps, n / opt.fps,
                  cut_short ? "cut short by --to" : runStatusName(m.status));
      if (!m.reason.empty() && !cut_short) std::printf("  reason: %s\n", m.reason.c_str());
      std::printf("  %s\n", gl->description().c_str());
      const double per_frame = (sink.renderSeconds() + sink.pngSeconds() + sink.videoSeconds()) / n;
      std::printf("  per frame %.1f ms render, %.1f ms png, %.1f ms to ffmpeg: %.1f frames/s; wall %.1f s in all\n",
                  1e3 * sink.renderSeconds() / n, 1e3 * sink.pngSeconds() / n, 1e3 * sink.videoSeconds() / n,
                  1.0 / per_frame, wall);
      std::printf("  results in %s/ (frames/, frames.csv%s)%s%s\n", dir.c_str(), opt.no_video ? "" : ", video.mp4",
                  opt.strip.empty() ? "" : ", strip ", opt.strip.c_str());
    }
  } catch (const WriteError& e) {
    cleanUp();
    return fail({std::string("error: --out: ") + e.what()});
  } catch (...) {
    cleanUp();
    throw;
  }
  return code;
#endif
}

}  // namespace amfce
