#pragma once
// A collapse movie: every snapshot of a run drawn with one fixed camera, a time
// stamp and the largest body's mass fraction, fed as raw RGB frames through a pipe
// to Debian's ffmpeg (H.264 in MP4).
#include <string>

#include "render/view.hpp"

namespace cairn::render {

struct MovieOptions {
  ViewOptions view;                 // view.stamp is replaced per frame; width and height must be even
  int fps = 5;                      // frames per second of the movie
  int frames_per_snapshot = 1;      // each snapshot is held this many frames
  std::string ffmpeg = "ffmpeg";    // the encoder program
};
void validate(const MovieOptions& options);   // throws cairn::Error naming the option

struct MovieResult {
  std::size_t n_snapshots = 0;
  std::size_t n_frames = 0;
};

// The camera is fitted to the first snapshot (the cloud before collapse, its widest
// state) unless options.view.half_width_m is set, and kept for every frame. Writes
// `out_path` atomically. Throws FileError for an unreadable run or a failed encoder.
MovieResult write_movie(const std::string& run_dir, const std::string& out_path, const MovieOptions& options);

// "t = 3.52 d" (seconds, hours, days or years, whichever reads best).
std::string time_stamp(double time_s);

}  // namespace cairn::render
