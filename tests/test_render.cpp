// amfce render as a user meets it: the real binary, run through the shell in a fresh directory.
// Bad input exits with 2, one `error:` line, nothing written, on any machine. What rendering
// needs and lacks (an EGL library, ffmpeg) exits with 3 and one line naming it; those paths are
// forced here (a library name that does not exist, an empty PATH) so that every machine tests
// them. Where the machine can render (headless Mesa EGL is enough), tiny renders check the
// frames themselves; where it cannot, the same tests assert the one-line message instead.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#if AMFCE_WITH_MUJOCO
#include "amfce/viz/frame_output.hpp"
#endif
#include "cli_support.hpp"

namespace {

namespace fs = std::filesystem;
using namespace amfce::testing_support;

using Result = RunResult;

class RenderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    scratch_ = std::make_unique<Scratch>("amfce_render_");
    work_ = scratch_->work;
    cap_ = scratch_->cap;
  }
  void TearDown() override { scratch_.reset(); }

  /// Runs `amfce render ARGS` with `env` (VAR=value words) in front.
  Result render(const std::vector<std::string>& args, const std::string& env = "") {
    std::vector<std::string> a{"render"};
    a.insert(a.end(), args.begin(), args.end());
    return runAmfce(*scratch_, a, env);
  }

  /// One `error:` line containing `what`, exit `code`, nothing on stdout, `before` unchanged.
  void expectRefusal(const Result& r, int code, const std::string& what, const std::map<std::string, long long>& before) {
    EXPECT_EQ(r.code, code) << r.err;
    ASSERT_EQ(r.err_lines.size(), 1u) << r.err;
    EXPECT_EQ(r.err_lines[0].rfind("error: ", 0), 0u) << r.err_lines[0];
    EXPECT_NE(r.err_lines[0].find(what), std::string::npos) << "missing '" << what << "' in: " << r.err_lines[0];
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(snapshot(work_), before) << "a refused render created or changed files";
  }

  std::unique_ptr<Scratch> scratch_;
  fs::path work_, cap_;
};

struct BadRender {
  std::string name;
  std::vector<std::string> args;
  std::string expect;
};

class RenderBadInput : public RenderCli, public ::testing::WithParamInterface<BadRender> {};

TEST_P(RenderBadInput, ExitsTwoWithOneLineAndWritesNothing) {
  const BadRender& c = GetParam();
  std::ofstream(work_ / "afile") << "a regular file, not a directory";
  fs::create_directories(work_ / "full");
  std::ofstream(work_ / "full" / "old") << "a previous result";
  const auto before = snapshot(work_);
  expectRefusal(render(c.args), 2, c.expect, before);
}

INSTANTIATE_TEST_SUITE_P(
    Rejects, RenderBadInput,
    ::testing::Values(
        BadRender{"unknown_engine", {"hover", "--engine", "bullet", "--out", "o"}, "key 'engine' = bullet"},
        BadRender{"missing_out", {"hover"}, "key 'out' is required"},
        BadRender{"unknown_camera", {"hover", "--camera", "top", "--out", "o"}, "key 'camera' = top: must be vehicle or saw"},
        BadRender{"empty_out", {"hover", "--out", ""}, "key 'out' = \"\""},
        BadRender{"out_under_a_file", {"hover", "--out", "afile/frames", "--no-video"}, "error: --out: "},
        BadRender{"out_not_empty", {"hover", "--out", "full"}, "use --force"},
        BadRender{"odd_width", {"hover", "--out", "o", "--width", "161"}, "key 'width' = 161"},
        BadRender{"zero_fps", {"hover", "--out", "o", "--fps", "0"}, "key 'fps' = 0"},
        BadRender{"window_backwards", {"hover", "--out", "o", "--from", "2", "--to", "1"}, "key 'to' = 1"},
        BadRender{"strip_not_png", {"cut_ideal", "--out", "o", "--strip", "s.jpg"}, "key 'strip' = s.jpg"},
        BadRender{"strip_without_cut", {"hover", "--out", "o", "--strip", "s.png"}, "does not cut the branch"},
        BadRender{"unknown_scenario", {"nosuch", "--out", "o"}, "nosuch"},
        BadRender{"unknown_controller", {"hover", "--out", "o", "--controller", "lqr"}, "key 'controller' = lqr"}),
    [](const ::testing::TestParamInfo<BadRender>& i) { return i.param.name; });

// --- what the machine lacks, forced ---------------------------------------------------------

TEST_F(RenderCli, MissingEglLibraryIsOneLineExitThreeAndNothingWritten) {
  const auto before = snapshot(work_);
  const Result r = render({"hover", "--to", "0.1", "--out", "o", "--no-video"},
                          "AMFCE_EGL_LIBRARY=libEGL-not-installed.so.9");
#if AMFCE_WITH_MUJOCO
  expectRefusal(r, 3, "libEGL-not-installed.so.9", before);
  EXPECT_NE(r.err_lines.at(0).find("libegl1"), std::string::npos) << "names the Debian packages";
#else
  expectRefusal(r, 3, "AMFCE_WITH_MUJOCO=OFF", before);
#endif
}

TEST_F(RenderCli, MissingFfmpegIsOneLineExitThreeAndNothingWritten) {
  fs::create_directories(work_ / "emptybin");
  const auto before = snapshot(work_);
  const Result r = render({"hover", "--to", "0.1", "--out", "o"}, "PATH=" + quote((work_ / "emptybin").string()));
#if AMFCE_WITH_MUJOCO
  expectRefusal(r, 3, "ffmpeg not found", before);
#else
  expectRefusal(r, 3, "AMFCE_WITH_MUJOCO=OFF", before);
#endif
}

// --- what the machine can do ----------------------------------------------------------------

#if AMFCE_WITH_MUJOCO

/// Frames that are the right size and show something (not one flat colour).
void expectFrames(const fs::path& dir, int n_min, int width, int height) {
  std::vector<fs::path> pngs;
  for (const auto& e : fs::directory_iterator(dir / "frames")) pngs.push_back(e.path());
  EXPECT_GE(static_cast<int>(pngs.size()), n_min);
  // frames.csv: a header and one row per frame.
  EXPECT_EQ(lines(readAll(dir / "frames.csv")).size(), pngs.size() + 1);
  for (const auto& p : pngs) {
    amfce::viz::Image img;
    ASSERT_EQ(amfce::viz::readPng(p.string(), img), "") << p;
    EXPECT_EQ(img.width, width) << p;
    EXPECT_EQ(img.height, height) << p;
    double mean = 0.0, var = 0.0;
    for (const unsigned char v : img.rgb) mean += v;
    mean /= static_cast<double>(img.rgb.size());
    for (const unsigned char v : img.rgb) var += (v - mean) * (v - mean);
    var /= static_cast<double>(img.rgb.size());
    EXPECT_GT(std::sqrt(var), 10.0) << p << ": a uniform image (the scene was not drawn)";
    // Sky above, ground below: the top row is brighter and bluer than the bottom row.
    auto rowMean = [&](int y, int c) {
      double s = 0.0;
      for (int x = 0; x < img.width; ++x) s += img.rgb[3 * (static_cast<size_t>(y) * img.width + x) + c];
      return s / img.width;
    };
    EXPECT_GT(rowMean(height / 8, 2), rowMean(height - 1, 2) + 30.0) << p << ": not upright (sky blue at the top)";
  }
}

TEST_F(RenderCli, TinyHoverRenderWritesFramesOrSaysWhatIsMissing) {
  const auto before = snapshot(work_);
  const Result r = render({"hover", "--to", "0.1", "--width", "160", "--height", "90", "--out", "o", "--no-video"});
  if (r.code == 3) {  // this machine cannot render: the one line must say why
    expectRefusal(r, 3, "error: render: ", before);
    return;
  }
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("frames 160x90"), std::string::npos) << r.out;
  expectFrames(work_ / "o", 3, 160, 90);
  EXPECT_FALSE(fs::exists(work_ / "o" / "video.mp4")) << "--no-video";
  for (const auto& e : fs::directory_iterator(work_ / "o"))
    EXPECT_EQ(e.path().filename().string().rfind(".render-partial", 0), std::string::npos) << "staging left behind";
}

// The MuJoCo engine's own model and data drawn (not the renderer's copy of the scene).
TEST_F(RenderCli, MujocoEngineRenderWritesFramesOrSaysWhatIsMissing) {
  const auto before = snapshot(work_);
  const Result r = render({"hover", "--engine", "mujoco", "--to", "0.1", "--width", "160", "--height", "90", "--out",
                           "o", "--no-video"});
  if (r.code == 3) {
    expectRefusal(r, 3, "error: render: ", before);
    return;
  }
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find(" mujoco "), std::string::npos) << r.out;
  expectFrames(work_ / "o", 3, 160, 90);
}

TEST_F(RenderCli, VideoIsAnMp4OfTheFramesOrSaysWhatIsMissing) {
  const auto before = snapshot(work_);
  const Result r = render({"hover", "--to", "0.2", "--width", "160", "--height", "90", "--out", "o"});
  if (r.code == 3) {
    expectRefusal(r, 3, "error: render: ", before);
    return;
  }
  ASSERT_EQ(r.code, 0) << r.err;
  expectFrames(work_ / "o", 6, 160, 90);
  const std::string mp4 = readAll(work_ / "o" / "video.mp4");
  ASSERT_GT(mp4.size(), 1000u);
  EXPECT_EQ(mp4.substr(4, 4), "ftyp") << "an ISO media file";
  EXPECT_NE(mp4.find("avc1"), std::string::npos) << "H.264 video";

  // Rendering again over it (--force) replaces the whole render: fewer frames, and no video
  // left over from the first one.
  const Result again = render({"hover", "--to", "0.1", "--width", "160", "--height", "90", "--out", "o", "--force",
                               "--no-video"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_FALSE(fs::exists(work_ / "o" / "video.mp4"));
  const auto n = std::distance(fs::directory_iterator(work_ / "o" / "frames"), fs::directory_iterator());
  EXPECT_EQ(static_cast<size_t>(n) + 1, lines(readAll(work_ / "o" / "frames.csv")).size());
  EXPECT_LT(n, 6);
}

// The strip of the cut: four frames (approach, contact, cutting, release), each half size.
TEST_F(RenderCli, CutStripHasFourHalfSizeTilesOrSaysWhatIsMissing) {
  const auto before = snapshot(work_);
  const Result r = render({"cut_ideal", "--fps", "5", "--from", "48", "--width", "160", "--height", "90", "--out", "o",
                           "--no-video", "--strip", "strip.png"});
  if (r.code == 3) {
    expectRefusal(r, 3, "error: render: ", before);
    return;
  }
  ASSERT_EQ(r.code, 0) << r.err;
  amfce::viz::Image strip;
  ASSERT_EQ(amfce::viz::readPng((work_ / "strip.png").string(), strip), "");
  EXPECT_EQ(strip.width, 4 * 80 + 3 * 6);
  EXPECT_EQ(strip.height, 45);
  // The four tiles differ (four moments, not one frame four times).
  auto tile = [&](int i) {
    std::string t;
    for (int y = 0; y < 45; ++y)
      t.append(reinterpret_cast<const char*>(strip.rgb.data()) + 3 * (static_cast<size_t>(y) * strip.width + i * 86),
               3 * 80);
    return t;
  };
  for (int i = 1; i < 4; ++i) EXPECT_NE(tile(i), tile(i - 1)) << "tile " << i;
  expectFrames(work_ / "o", 3, 160, 90);
}

#endif  // AMFCE_WITH_MUJOCO

}  // namespace

#if AMFCE_WITH_MUJOCO
#include "amfce/model/params.hpp"
#include "amfce/viz/gl_context.hpp"
#include "amfce/viz/scene_renderer.hpp"

namespace {

/// The renderer's decorations, drawn directly (no mission): the blade shows as a yellow disc in
/// the saw's close-up, and a cut half way through darkens the bark at the kerf and nothing else.
TEST(RenderScene, BladeShowsAndTheKerfDarkensOnlyTheBarkAroundTheBlade) {
  std::string error;
  auto gl = amfce::viz::GlContext::create(error);
  if (!gl) GTEST_SKIP() << "no OpenGL context on this machine: " << error;
  amfce::PlantParams p;  // the default vehicle and branch (diameter 3 cm at (6, 0))
  amfce::viz::RenderSettings rs;
  rs.width = 480;
  rs.height = 270;
  rs.shadow_size = 512;
  amfce::viz::SceneRenderer r(p, rs);
  // The vehicle hovering with its blade 1.5 cm into the branch, heading north (the feed).
  const amfce::Airframe af = amfce::makeAirframe(p);
  const double rho = 0.5 * p.branch.diameter, z = -2.0;
  amfce::PlantState s;
  s.body.q_EB = amfce::Quat::Identity();
  s.body.p_EB_E = amfce::Vec3(p.branch.base.x() - rho + 0.015 - af.saw_tip_B.x(), p.branch.base.y() - af.saw_tip_B.y(),
                              z - af.saw_tip_B.z());
  amfce::CutState cut;
  cut.phase = amfce::ContactPhase::InKerf;
  cut.t_contact = 1.0;
  cut.feed_dir_E = amfce::Vec3::UnitX();
  cut.entry_point_E = amfce::Vec3(p.branch.base.x() - rho, p.branch.base.y(), z);
  cut.z_cut = z;
  r.setCut(cut);  // depth 0: no kerf yet
  r.pose(s, 2.0);
  r.setView(amfce::viz::SceneRenderer::View::Saw);
  std::vector<unsigned char> before, after;
  r.render(before);
  cut.depth = 0.015;
  r.setCut(cut);
  r.render(after);
  ASSERT_EQ(before.size(), after.size());
  long yellow = 0, changed = 0, changed_darker = 0, changed_dark = 0;  // pixels
  for (std::size_t i = 0; i < before.size(); i += 3) {
    const int R = before[i], G = before[i + 1], B = before[i + 2];
    if (R > 200 && G > 150 && B < 90) ++yellow;
    if (std::abs(R - after[i]) + std::abs(G - after[i + 1]) + std::abs(B - after[i + 2]) > 30) {
      ++changed;
      // Darker than it was: the slot in the bark, its edges blended with the bark or the
      // blade by the multisampling; most of it dark itself.
      if (after[i] + after[i + 1] + after[i + 2] < R + G + B) ++changed_darker;
      if (std::max({after[i], after[i + 1], after[i + 2]}) < 90) ++changed_dark;
    }
  }
  EXPECT_GT(yellow, 2000) << "the blade's disc is not in the close-up";
  EXPECT_GT(changed, 40) << "the kerf is not drawn";
  EXPECT_EQ(changed_darker, changed) << "the kerf made pixels brighter";
  EXPECT_GT(changed_dark, 0.8 * changed) << "the kerf is not dark";
  EXPECT_LT(changed, 0.05 * rs.width * rs.height) << "the kerf changed more than the bark around the blade";
}

}  // namespace
#endif
