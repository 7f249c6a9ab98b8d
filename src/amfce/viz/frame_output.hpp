// Where rendered frames go: PNG files (libpng) and an H.264 MP4 encoded by an ffmpeg child
// process that reads raw RGB on its standard input.
#pragma once

#include <string>
#include <sys/types.h>
#include <vector>

namespace amfce::viz {

/// An 8-bit RGB image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // width * height * 3
};

/// Writes `img` as PNG to `path` (zlib level `level`, 0..9: 1 for frames, 9 for figures);
/// empty on success, else one line.
std::string writePng(const std::string& path, const Image& img, int level = 1);
/// Reads an 8-bit RGB PNG (tests and tools); empty on success, else one line.
std::string readPng(const std::string& path, Image& img);

/// Images side by side, each scaled down by the whole factor `shrink` (box filter), separated
/// by `gap` white pixels. All images must have the same size.
Image tileRow(const std::vector<Image>& images, int shrink, int gap);

/// The executable `name` on $PATH, or empty.
std::string findOnPath(const std::string& name);

/// ffmpeg encoding raw RGB frames into an H.264 (libx264, yuv420p) MP4.
class VideoEncoder {
 public:
  VideoEncoder() = default;
  ~VideoEncoder();  // a still-running encoder is killed
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;

  /// Starts `ffmpeg` writing `path`; its messages go to `log_path`. Empty on success.
  std::string start(const std::string& ffmpeg, const std::string& path, const std::string& log_path, int width,
                    int height, double fps);
  /// One frame of width*height*3 bytes, rows top to bottom. Empty on success.
  std::string write(const std::vector<unsigned char>& rgb);
  /// Closes the input and waits; empty if ffmpeg exited with status 0, else the reason.
  std::string finish();

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string log_path_;
};

}  // namespace amfce::viz
