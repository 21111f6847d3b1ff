#include "render/movie.hpp"

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <sys/wait.h>

#include "analysis/aggregates.hpp"
#include "analysis/catalogue.hpp"
#include "core/error.hpp"
#include "core/formats.hpp"
#include "core/units.hpp"

namespace cairn::render {

namespace fs = std::filesystem;

void validate(const MovieOptions& o) {
  validate(o.view);
  if (o.view.raster.width % 2 != 0 || o.view.raster.height % 2 != 0)
    throw Error("--movie: width and height must be even for H.264 (got " + std::to_string(o.view.raster.width) +
                "x" + std::to_string(o.view.raster.height) + ")");
  if (o.fps < 1 || o.fps > 120) throw Error("--fps: must be 1 to 120");
  if (o.frames_per_snapshot < 1 || o.frames_per_snapshot > 1000) throw Error("--frames-per-snapshot: must be 1 to 1000");
  if (o.view.aggregate) throw Error("--movie draws the whole cloud; --aggregate is for a single snapshot");
}

std::string time_stamp(double t) {
  const double day = 86400.0, year = 365.25 * day;
  if (t < 3600.0) return "t = " + format_number(t, 3) + " s";
  if (t < 2 * day) return "t = " + format_number(t / 3600.0, 3) + " h";
  if (t < year) return "t = " + format_number(t / day, 3) + " d";
  return "t = " + format_number(t / year, 3) + " yr";
}

namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// SIGPIPE ignored while frames go down the pipe, so a dying encoder is an error, not a kill.
struct IgnoreSigpipe {
  void (*previous)(int);
  IgnoreSigpipe() : previous(std::signal(SIGPIPE, SIG_IGN)) {}
  ~IgnoreSigpipe() { std::signal(SIGPIPE, previous); }
};

}  // namespace

MovieResult write_movie(const std::string& run_dir, const std::string& out_path, const MovieOptions& o) {
  validate(o);
  if (!fs::is_directory(run_dir)) throw FileError(run_dir, "", "is not a run folder");
  const std::vector<std::string> files = list_snapshot_series(run_dir);
  if (files.empty()) throw FileError(run_dir, "", "no snapshots found (expected snap_NNNNNN.h5)");

  const fs::path out(out_path);
  if (!out.parent_path().empty()) fs::create_directories(out.parent_path());
  const fs::path partial = out.parent_path() / (out.stem().string() + ".partial" + out.extension().string());
  const int w = o.view.raster.width, h = o.view.raster.height;
  const std::string cmd = shell_quote(o.ffmpeg) + " -y -loglevel error -f rawvideo -pix_fmt rgb24 -s " +
                          std::to_string(w) + "x" + std::to_string(h) + " -framerate " + std::to_string(o.fps) +
                          " -i - -c:v libx264 -preset veryfast -crf 20 -pix_fmt yuv420p -movflags +faststart " +
                          shell_quote(partial.string());

  MovieResult result;
  ViewOptions view = o.view;
  Camera camera;
  IgnoreSigpipe guard;
  FILE* pipe = ::popen(cmd.c_str(), "w");
  if (!pipe) throw FileError(out_path, "", "cannot start " + o.ffmpeg);
  try {
    for (std::size_t k = 0; k < files.size(); ++k) {
      const Snapshot snap = load_snapshot_any(files[k]).snapshot;
      const Particles p = inertial_particles(snap);
      if (p.empty()) throw FileError(files[k], "", "holds no particles");
      if (k == 0) camera = fit_camera(p, {}, view);
      const Aggregates agg = find_aggregates(p, view.aggregates);
      const double cloud_mass = snap.cloud && snap.cloud->mass_kg > 0 ? snap.cloud->mass_kg : total_mass_kg(p);
      const double largest = agg.size() ? agg.mass_kg[0] / cloud_mass : 0.0;
      view.stamp = {time_stamp(snap.time_s), "largest body: " + format_number(100.0 * largest, 3) + "% of the mass"};
      double cmin = 0, cmax = 1;
      const SphereSet spheres = make_spheres(p, {}, view, &agg, nullptr, cmin, cmax);
      Image frame = render_spheres(spheres, camera, view.raster);
      decorate(frame, camera, view, cmin, cmax);
      for (int rep = 0; rep < o.frames_per_snapshot; ++rep) {
        if (std::fwrite(frame.rgb.data(), 1, frame.rgb.size(), pipe) != frame.rgb.size())
          throw FileError(out_path, "", o.ffmpeg + " stopped reading frames (see its message above)");
        ++result.n_frames;
      }
      ++result.n_snapshots;
    }
  } catch (...) {
    ::pclose(pipe);
    std::error_code ec;
    fs::remove(partial, ec);
    throw;
  }
  const int status = ::pclose(pipe);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::error_code ec;
    fs::remove(partial, ec);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
      throw FileError(out_path, "", o.ffmpeg + " not found (install Debian's ffmpeg: scripts/setup)");
    throw FileError(out_path, "", o.ffmpeg + " failed (exit status " +
                                      std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")");
  }
  fs::rename(partial, out);
  return result;
}

}  // namespace cairn::render
