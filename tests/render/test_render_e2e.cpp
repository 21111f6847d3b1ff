// `cairn render` as a user runs it: a PNG of a snapshot, byte-identical across runs
// and thread counts; a movie whose frame count ffprobe confirms; the XDMF and HTML
// modes; one-line errors for bad input.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "render/image.hpp"
#include "render/movie.hpp"
#include "render_testing.hpp"
#include "testing/text_file.hpp"

namespace cairn::render {
namespace {

namespace fs = std::filesystem;
using cairn::testing::read_text;

std::string cairn(const std::string& args) { return std::string(CAIRN_BINARY) + " " + args; }

TEST(RenderE2E, APictureIsTheSameInEveryRunAndForAnyThreadCount) {
  const fs::path dir = testing::fresh_dir("e2e_png");
  const fs::path snap = dir / "snap_000000.h5";
  write_snapshot(snap.string(), testing::rods_snapshot());
  const std::string common = snap.string() + " --width 400 --height 300 ";
  auto a = testing::run_program(cairn("render " + common + "--view pole --out " + (dir / "a.png").string() + " --threads 1"));
  ASSERT_EQ(a.exit_code, 0) << a.text;
  auto b = testing::run_program(cairn("render " + common + "--view pole --out " + (dir / "b.png").string() + " --threads 2"));
  ASSERT_EQ(b.exit_code, 0) << b.text;
  EXPECT_EQ(read_text(dir / "a.png"), read_text(dir / "b.png"));
  const Image im = read_png((dir / "a.png").string());
  EXPECT_EQ(im.width, 400);
  EXPECT_EQ(im.height, 300);
  for (const char* extra : {"--projection perspective --view equator", "--colour-by speed --view x",
                            "--colour-by column --column beta --aggregate 0", "--colour-by spin --view 1,1,1"}) {
    auto r = testing::run_program(cairn("render " + common + extra + " --out " + (dir / "c.png").string()));
    EXPECT_EQ(r.exit_code, 0) << extra << ": " << r.text;
  }
}

TEST(RenderE2E, BadInputGivesOneLineNamingIt) {
  const fs::path dir = testing::fresh_dir("e2e_bad");
  const fs::path snap = dir / "snap_000000.h5";
  write_snapshot(snap.string(), testing::rods_snapshot());
  struct Case {
    std::string args, says;
  };
  for (const Case& c : {Case{snap.string() + " --out x.png --view sideways", "--view"},
                        Case{snap.string() + " --out x.png --aggregate 50", "--aggregate"},
                        Case{snap.string() + " --out x.png --colour-by column --column nope", "nope"},
                        Case{(dir / "missing.h5").string() + " --out x.png", "missing.h5"},
                        Case{snap.string(), "exactly one of"},
                        Case{"--html " + (dir / "none.md").string(), "none.md"}}) {
    const auto r = testing::run_program(cairn("render " + c.args));
    EXPECT_EQ(r.exit_code, 1) << c.args << ": " << r.text;
    EXPECT_NE(r.text.find(c.says), std::string::npos) << c.args << ": " << r.text;
    EXPECT_EQ(std::count(r.text.begin(), r.text.end(), '\n'), 1) << r.text;
  }
}

TEST(RenderE2E, AMovieHasOneFrameperSnapshotHeld) {
  if (!testing::have_program("ffmpeg") || !testing::have_program("ffprobe"))
    GTEST_SKIP() << "ffmpeg/ffprobe not installed (scripts/setup installs them)";
  const fs::path run = testing::fresh_dir("e2e_movie");
  // A cloud that shrinks over three snapshots.
  for (int k = 0; k < 3; ++k) {
    Snapshot s = testing::rods_snapshot(1000.0 * k, 1.0 - 0.3 * k);
    s.step = 10 * k;
    write_snapshot((run / snapshot_file_name(s.step)).string(), s);
  }
  const fs::path mp4 = run / "movie" / "collapse.mp4";
  const auto r = testing::run_program(cairn("render " + run.string() + " --movie " + mp4.string() +
                                            " --width 320 --height 240 --frames-per-snapshot 2 --fps 4"));
  ASSERT_EQ(r.exit_code, 0) << r.text;
  ASSERT_TRUE(fs::exists(mp4));
  EXPECT_FALSE(fs::exists(run / "movie" / "collapse.partial.mp4"));
  const auto probe = testing::run_program("ffprobe -v error -count_frames -select_streams v:0 -show_entries "
                                          "stream=nb_read_frames,width,height -of csv=p=0 " + mp4.string());
  ASSERT_EQ(probe.exit_code, 0) << probe.text;
  EXPECT_EQ(probe.text, "320,240,6\n");
  // Odd sizes cannot be H.264: refused before anything is written.
  const auto odd = testing::run_program(cairn("render " + run.string() + " --movie " + (run / "odd.mp4").string() +
                                              " --width 321 --height 240"));
  EXPECT_EQ(odd.exit_code, 1);
  EXPECT_NE(odd.text.find("even"), std::string::npos) << odd.text;
}

TEST(RenderE2E, TimeStampsReadInSensibleUnits) {
  EXPECT_EQ(time_stamp(12.0), "t = 12 s");
  EXPECT_EQ(time_stamp(7200.0), "t = 2 h");
  EXPECT_EQ(time_stamp(3.5 * 86400.0), "t = 3.5 d");
  EXPECT_EQ(time_stamp(2.0 * 365.25 * 86400.0), "t = 2 yr");
}

TEST(RenderE2E, XdmfAndGalleryModes) {
  const fs::path run = testing::fresh_dir("e2e_xdmf");
  write_snapshot((run / "snap_000000.h5").string(), testing::rods_snapshot());
  auto r = testing::run_program(cairn("render " + run.string() + " --xdmf"));
  ASSERT_EQ(r.exit_code, 0) << r.text;
  EXPECT_TRUE(fs::exists(run / "snapshots.xmf"));
  // Provenance: the version line and the command line (its "--" inside an attribute).
  const std::string xmf = testing::read_text(run / "snapshots.xmf");
  EXPECT_NE(xmf.find("<Information Name=\"written_by\" Value=\"cairn "), std::string::npos) << xmf;
  EXPECT_NE(xmf.find("<Information Name=\"command_line\" Value=\""), std::string::npos) << xmf;
  EXPECT_NE(xmf.find(" --xdmf\"/>"), std::string::npos) << xmf;
  r = testing::run_program(cairn("render " + (run / "snap_000000.h5").string() + " --gallery " +
                                 (run / "gallery").string() + " --gallery-count 2 --gallery-size 96"));
  ASSERT_EQ(r.exit_code, 0) << r.text;
  EXPECT_TRUE(fs::exists(run / "gallery" / "gallery.md"));
  EXPECT_TRUE(fs::exists(run / "gallery" / "gallery_agg1_pole.png"));
  EXPECT_FALSE(fs::exists(run / "gallery" / "gallery_agg2_pole.png"));
}

}  // namespace
}  // namespace cairn::render
