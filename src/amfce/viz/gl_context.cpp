#include "amfce/viz/gl_context.hpp"

#include <dlfcn.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdlib>

namespace amfce::viz {

struct GlContext::Impl {
  void* lib = nullptr;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  PFNEGLMAKECURRENTPROC makeCurrent = nullptr;
  PFNEGLDESTROYCONTEXTPROC destroyContext = nullptr;
  PFNEGLTERMINATEPROC terminate = nullptr;
};

namespace {

template <class F>
bool load(void* lib, const char* name, F& f) {
  f = reinterpret_cast<F>(dlsym(lib, name));
  return f != nullptr;
}

}  // namespace

std::unique_ptr<GlContext> GlContext::create(std::string& error) {
  const char* env = std::getenv("AMFCE_EGL_LIBRARY");
  const std::string libname = env != nullptr && *env != '\0' ? env : "libEGL.so.1";
  auto impl = std::make_unique<Impl>();
  // RTLD_GLOBAL: MuJoCo's GL loader finds eglGetProcAddress among the loaded libraries.
  impl->lib = dlopen(libname.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (impl->lib == nullptr) {
    error = "rendering needs the EGL library " + libname +
            ", which cannot be loaded (Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri)";
    return nullptr;
  }
  void* lib = impl->lib;
  PFNEGLGETPROCADDRESSPROC getProcAddress = nullptr;
  PFNEGLGETDISPLAYPROC getDisplay = nullptr;
  PFNEGLINITIALIZEPROC initialize = nullptr;
  PFNEGLCHOOSECONFIGPROC chooseConfig = nullptr;
  PFNEGLBINDAPIPROC bindApi = nullptr;
  PFNEGLCREATECONTEXTPROC createContext = nullptr;
  PFNEGLQUERYSTRINGPROC queryString = nullptr;
  if (!load(lib, "eglGetProcAddress", getProcAddress) || !load(lib, "eglGetDisplay", getDisplay) ||
      !load(lib, "eglInitialize", initialize) || !load(lib, "eglChooseConfig", chooseConfig) ||
      !load(lib, "eglBindAPI", bindApi) || !load(lib, "eglCreateContext", createContext) ||
      !load(lib, "eglQueryString", queryString) || !load(lib, "eglMakeCurrent", impl->makeCurrent) ||
      !load(lib, "eglDestroyContext", impl->destroyContext) || !load(lib, "eglTerminate", impl->terminate)) {
    error = "rendering needs EGL 1.4 or later; " + libname + " lacks its functions (Debian package libegl1)";
    dlclose(lib);
    return nullptr;
  }

  // Displays to try, best first: Mesa's surfaceless platform (no window system at all), the
  // first EGL device (a GPU or the software device), then the default display (X11/Wayland).
  const char* client_ext = queryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  const std::string ext = client_ext != nullptr ? client_ext : "";
  auto has = [&](const char* e) { return ext.find(e) != std::string::npos; };
  auto getPlatformDisplay =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(getProcAddress("eglGetPlatformDisplayEXT"));
  std::string platform;
  EGLint major = 0, minor = 0;
  auto tryDisplay = [&](EGLDisplay d, const char* name) {
    if (d == EGL_NO_DISPLAY || initialize(d, &major, &minor) != EGL_TRUE) return false;
    impl->display = d;
    platform = name;
    return true;
  };
  bool ok = false;
  if (getPlatformDisplay != nullptr && has("EGL_MESA_platform_surfaceless"))
    ok = tryDisplay(getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr), "surfaceless");
  if (!ok && getPlatformDisplay != nullptr && has("EGL_EXT_platform_device")) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(getProcAddress("eglQueryDevicesEXT"));
    EGLDeviceEXT devices[8];
    EGLint n = 0;
    if (queryDevices != nullptr && queryDevices(8, devices, &n) == EGL_TRUE)
      for (EGLint i = 0; i < n && !ok; ++i)
        ok = tryDisplay(getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr), "device");
  }
  if (!ok) ok = tryDisplay(getDisplay(EGL_DEFAULT_DISPLAY), "default display");
  if (!ok) {
    error = "rendering found no usable EGL display: " + libname +
            " has no driver for this machine (Debian packages libegl-mesa0 libgl1-mesa-dri)";
    dlclose(lib);
    return nullptr;
  }

  const EGLint config_attribs[] = {EGL_RED_SIZE,        8, EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8,
                                   EGL_DEPTH_SIZE,      24, EGL_STENCIL_SIZE, 8,
                                   EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT,   EGL_SURFACE_TYPE, EGL_PBUFFER_BIT,
                                   EGL_NONE};
  EGLConfig config = nullptr;
  EGLint n_config = 0;
  if (chooseConfig(impl->display, config_attribs, &config, 1, &n_config) != EGL_TRUE || n_config < 1) {
    // Surfaceless drivers may list configs without a depth buffer; MuJoCo renders into its own
    // framebuffer object, so any desktop-GL config does.
    // (EGL_SURFACE_TYPE defaults to windows, which a surfaceless display has none of.)
    const EGLint any_gl[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    if (chooseConfig(impl->display, any_gl, &config, 1, &n_config) != EGL_TRUE || n_config < 1) {
      error = "rendering needs desktop OpenGL through EGL; the " + platform +
              " EGL display offers none (Debian package libgl1-mesa-dri)";
      impl->terminate(impl->display);
      dlclose(lib);
      return nullptr;
    }
  }
  if (bindApi(EGL_OPENGL_API) != EGL_TRUE ||
      (impl->context = createContext(impl->display, config, EGL_NO_CONTEXT, nullptr)) == EGL_NO_CONTEXT ||
      impl->makeCurrent(impl->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl->context) != EGL_TRUE) {
    error = "rendering could not make an OpenGL context current on the " + platform +
            " EGL display (needs EGL_KHR_surfaceless_context; Debian package libegl-mesa0)";
    if (impl->context != EGL_NO_CONTEXT) impl->destroyContext(impl->display, impl->context);
    impl->terminate(impl->display);
    dlclose(lib);
    return nullptr;
  }

  std::unique_ptr<GlContext> ctx(new GlContext());
  ctx->description_ = "EGL " + std::to_string(major) + "." + std::to_string(minor) + " (" + platform + ")";
  using GetString = const unsigned char* (*)(unsigned int);
  if (auto glGetString = reinterpret_cast<GetString>(getProcAddress("glGetString"))) {
    constexpr unsigned int kGlRenderer = 0x1F01, kGlVersion = 0x1F02;
    const unsigned char* r = glGetString(kGlRenderer);
    const unsigned char* v = glGetString(kGlVersion);
    if (r != nullptr) ctx->description_ += ", " + std::string(reinterpret_cast<const char*>(r));
    if (v != nullptr) ctx->description_ += ", OpenGL " + std::string(reinterpret_cast<const char*>(v));
  }
  ctx->impl_ = std::move(impl);
  return ctx;
}

GlContext::~GlContext() {
  if (!impl_) return;
  impl_->makeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
  impl_->destroyContext(impl_->display, impl_->context);
  // No eglTerminate: it makes Mesa unload its driver, whose few blocks still allocated then
  // count as leaks (LeakSanitizer in `make test`); the display stays initialised for the next
  // context (eglInitialize on it again is a no-op) and the process's exit frees it. The library
  // stays loaded too: MuJoCo keeps GL function pointers resolved through it.
}

}  // namespace amfce::viz
