#include "amfce/viz/frame_output.hpp"

#include <png.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fcntl.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>

extern char** environ;

namespace amfce::viz {
namespace {

struct FileCloser {
  void operator()(std::FILE* f) const {
    if (f != nullptr) std::fclose(f);
  }
};

/// libpng reports errors by longjmp; its message is kept here.
struct PngError {
  char text[200] = "";
};
void pngError(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(e->text, sizeof(e->text), "%s", msg);
  png_longjmp(png, 1);
}
void pngWarning(png_structp, png_const_charp) {}

}  // namespace

std::string writePng(const std::string& path, const Image& img, int level) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(path.c_str(), "wb"));
  if (!f) return "cannot write " + path + ": " + std::strerror(errno);
  PngError err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, pngError, pngWarning);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return "cannot write " + path + ": out of memory";
  }
  std::vector<png_bytep> rows(img.height);
  for (int y = 0; y < img.height; ++y)
    rows[y] = const_cast<png_bytep>(img.rgb.data() + static_cast<size_t>(3) * img.width * y);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return "cannot write " + path + ": " + err.text;
  }
  png_init_io(png, f.get());
  png_set_compression_level(png, level);
  // Fast levels (the frames): one cheap row filter, half the time of libpng's adaptive choice
  // for 15 % more bytes; slow levels (the strip): the adaptive choice, the smallest file.
  if (level <= 3) png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_UP);
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fflush(f.get()) != 0 || std::ferror(f.get())) return "cannot write " + path + ": " + std::strerror(errno);
  if (std::fclose(f.release()) != 0) return "cannot write " + path + ": " + std::strerror(errno);
  return "";
}

std::string readPng(const std::string& path, Image& img) {
  png_image im;
  std::memset(&im, 0, sizeof(im));
  im.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&im, path.c_str()) == 0) return "cannot read " + path + ": " + im.message;
  im.format = PNG_FORMAT_RGB;
  img.width = static_cast<int>(im.width);
  img.height = static_cast<int>(im.height);
  img.rgb.resize(PNG_IMAGE_SIZE(im));
  if (png_image_finish_read(&im, nullptr, img.rgb.data(), 0, nullptr) == 0) {
    png_image_free(&im);
    return "cannot read " + path + ": " + im.message;
  }
  return "";
}

Image tileRow(const std::vector<Image>& images, int shrink, int gap) {
  Image out;
  if (images.empty()) return out;
  const int w = images[0].width / shrink, h = images[0].height / shrink;
  const int n = static_cast<int>(images.size());
  out.width = n * w + (n - 1) * gap;
  out.height = h;
  out.rgb.assign(static_cast<size_t>(3) * out.width * out.height, 255);
  for (int i = 0; i < n; ++i) {
    const Image& src = images[i];
    const int x0 = i * (w + gap);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int c = 0; c < 3; ++c) {
          int sum = 0;
          for (int dy = 0; dy < shrink; ++dy)
            for (int dx = 0; dx < shrink; ++dx)
              sum += src.rgb[3 * (static_cast<size_t>(y * shrink + dy) * src.width + x * shrink + dx) + c];
          out.rgb[3 * (static_cast<size_t>(y) * out.width + x0 + x) + c] =
              static_cast<unsigned char>((sum + shrink * shrink / 2) / (shrink * shrink));
        }
  }
  return out;
}

std::string findOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return "";
  std::string all = path;
  size_t start = 0;
  while (start <= all.size()) {
    size_t end = all.find(':', start);
    if (end == std::string::npos) end = all.size();
    const std::string dir = all.substr(start, end - start);
    if (!dir.empty()) {
      const std::string candidate = dir + "/" + name;
      struct stat st{};
      if (stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(candidate.c_str(), X_OK) == 0)
        return candidate;
    }
    start = end + 1;
  }
  return "";
}

VideoEncoder::~VideoEncoder() {
  if (fd_ >= 0) close(fd_);
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    int status = 0;
    waitpid(pid_, &status, 0);
  }
}

std::string VideoEncoder::start(const std::string& ffmpeg, const std::string& path, const std::string& log_path,
                                int width, int height, double fps) {
  log_path_ = log_path;
  int fds[2];
  if (pipe(fds) != 0) return std::string("cannot start ffmpeg: pipe: ") + std::strerror(errno);
  fcntl(fds[1], F_SETFD, FD_CLOEXEC);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
  posix_spawn_file_actions_addclose(&fa, fds[0]);
  posix_spawn_file_actions_addopen(&fa, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  char fps_text[32], size_text[32];
  std::snprintf(fps_text, sizeof(fps_text), "%.9g", fps);
  std::snprintf(size_text, sizeof(size_text), "%dx%d", width, height);
  const std::vector<std::string> args = {
      ffmpeg, "-hide_banner", "-nostdin", "-loglevel", "error", "-y",
      "-f", "rawvideo", "-pix_fmt", "rgb24", "-video_size", size_text, "-framerate", fps_text, "-i", "pipe:0",
      "-c:v", "libx264", "-preset", "veryfast", "-crf", "20", "-pix_fmt", "yuv420p", "-movflags", "+faststart",
      "-f", "mp4", path};
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const int rc = posix_spawn(&pid_, ffmpeg.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[0]);
  if (rc != 0) {
    close(fds[1]);
    pid_ = -1;
    return "cannot start " + ffmpeg + ": " + std::strerror(rc);
  }
  fd_ = fds[1];
  // A write to an encoder that has died must fail with EPIPE, not end this process.
  std::signal(SIGPIPE, SIG_IGN);
  return "";
}

std::string VideoEncoder::write(const std::vector<unsigned char>& rgb) {
  size_t off = 0;
  while (off < rgb.size()) {
    const ssize_t n = ::write(fd_, rgb.data() + off, rgb.size() - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string reason = std::strerror(errno);
      const std::string why = finish();
      return why.empty() ? "ffmpeg stopped reading frames (" + reason + ")" : why;
    }
    off += static_cast<size_t>(n);
  }
  return "";
}

std::string VideoEncoder::finish() {
  if (fd_ >= 0) {
    close(fd_);
    fd_ = -1;
  }
  if (pid_ <= 0) return "";
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return "";
  // The last line ffmpeg wrote names the reason.
  std::ifstream log(log_path_);
  std::string line, last;
  while (std::getline(log, line))
    if (!line.empty()) last = line;
  std::string why = WIFEXITED(status) ? "ffmpeg exited with status " + std::to_string(WEXITSTATUS(status))
                                      : "ffmpeg ended by signal " + std::to_string(WTERMSIG(status));
  if (!last.empty()) why += ": " + last;
  return why;
}

}  // namespace amfce::viz
