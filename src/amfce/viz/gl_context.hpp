// An offscreen OpenGL context without a display or a GPU: EGL with Mesa's surfaceless platform
// (software rasteriser llvmpipe when there is no GPU), falling back to EGL's device platform
// and to the default display. libEGL is opened at run time (dlopen), so that the amfce binary
// starts on a machine without it and only `amfce render` reports what is missing.
#pragma once

#include <memory>
#include <string>

namespace amfce::viz {

class GlContext {
 public:
  /// A current OpenGL (compatibility profile) context, or null with a one-line reason in `error`
  /// naming what is missing. The library opened is $AMFCE_EGL_LIBRARY if set, else libEGL.so.1.
  static std::unique_ptr<GlContext> create(std::string& error);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  /// "EGL 1.5 Mesa Project, surfaceless" and the like.
  const std::string& description() const { return description_; }

 private:
  GlContext() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string description_;
};

}  // namespace amfce::viz
