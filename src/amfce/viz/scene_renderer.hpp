// Draws the amfce MuJoCo scene offscreen into RGB images.
//
// Two sources of the pose: (1) the native engine's PlantState: the renderer keeps its own copy
// of the generated model, sets the vehicle's free joint from the state and shows the branch as
// cut (stump plus a crown that MuJoCo drops in the renderer's own copy of the scene) once the
// state says the cut is through; (2) a MuJoCo engine's own mjModel/mjData, drawn as they are.
// The camera follows the vehicle from the side and slightly above, aimed between the CoM and
// the saw tip, so that the branch and the blade stay in view.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "amfce/model/params.hpp"
#include "amfce/model/plant.hpp"

struct mjModel_;
struct mjData_;

namespace amfce::viz {

struct RenderSettings {
  int width = 1280, height = 720;  // px
  double distance = 4.2;            // m, camera to its look-at point
  double azimuth = 100.0;          // deg, MuJoCo's convention (90: looking towards +y_W, i.e. west)
  double elevation = -12.0;        // deg, negative: from above
  int shadow_size = 1024;           // px, shadow map (the software rasteriser pays for it)
  int samples = 4;                  // multisampling of the offscreen buffer
};

class SceneRenderer {
 public:
  /// Needs a current OpenGL context (GlContext). `engine_model` non-null: frames come from
  /// that model's data (poseFrom); null: the renderer compiles the scene of `p` itself (pose).
  /// Throws std::runtime_error with MuJoCo's message.
  SceneRenderer(const PlantParams& p, const RenderSettings& s, const mjModel_* engine_model = nullptr);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// Native engine: the vehicle at s.body, the branch cut through once s.cut.branch_cut (the
  /// crown then falls in the renderer's scene, advanced to time t).
  void pose(const PlantState& s, double t);
  /// MuJoCo engine: its data as it is (copied; the engine's model must be the one given above).
  void poseFrom(const mjData_* d);

  /// Where the camera looks: the whole vehicle (RenderSettings' distance and angles, at the
  /// midpoint of CoM and saw tip), or a close-up of the saw (0.35 m from its tip, from the side; across the feed once
  /// the blade has met the branch).
  enum class View { Vehicle, Saw };
  void setView(View v);

  /// The cut as it stands (either engine): the kerf is drawn from it. Not needed before contact.
  void setCut(const CutState& c);

  /// Renders the current pose; `rgb` gets width*height*3 bytes, rows top to bottom. The two
  /// texts are drawn at the top left (labels, values); empty: none.
  void render(std::vector<unsigned char>& rgb, const std::string& left = "", const std::string& right = "");

  int width() const { return settings_.width; }
  int height() const { return settings_.height; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RenderSettings settings_;
};

}  // namespace amfce::viz
