// SPDX-License-Identifier: GPL-2.0-or-later
// Format v1: every problem class of the validator, and OpenDataset / LoadFrame errors.
#include <sys/stat.h>

#include "format_fixtures.h"

namespace vsfix::datasets {
namespace {

using namespace format_test;
namespace fs = std::filesystem;
using test::HasProblem;
using test::ScratchDir;

TEST(ValidateDataset, ReportsTruncatedAndCorruptNetpbmFromTheHeader) {
  const fs::path dir = ScratchDir("bad_netpbm") / "data";
  Record(dir, 5, /*stereo=*/false, 1, ImageFormat::kNetpbm);
  const fs::path pgm = dir / "images/left/000003.pgm";
  fs::resize_file(pgm, fs::file_size(pgm) - 10);  // header intact, the last pixels cut
  std::ofstream(dir / "images/left/000001.pgm", std::ios::trunc) << "P2 4 4 255\n1 2 3";
  // Unlike PNG's 33-byte header, a netpbm header gives the pixel count: shallow checks see a cut.
  for (bool decode : {true, false}) {
    const std::vector<Problem> problems = ValidateDataset(dir, {.decode_images = decode});
    EXPECT_TRUE(
        HasProblem(problems, "frames.csv", 5,
                   {"left image 'images/left/000003.pgm'", "not a valid netpbm", "truncated"}))
        << test::Describe(problems);
    EXPECT_TRUE(
        HasProblem(problems, "frames.csv", 3, {"images/left/000001.pgm", "bad netpbm magic"}))
        << test::Describe(problems);
  }
}

// A PNG that is only its signature and an IHDR chunk declaring width x height (8-bit gray), with a
// correct CRC: what a hostile file needs to make a decoder allocate width x height bytes.
std::string PngHeaderOnly(std::uint32_t width, std::uint32_t height) {
  std::string chunk = "IHDR";
  for (std::uint32_t v : {width, height}) {
    for (int s = 24; s >= 0; s -= 8) chunk.push_back(static_cast<char>((v >> s) & 0xff));
  }
  chunk += std::string("\x08\x00\x00\x00\x00", 5);  // depth 8, gray, deflate, filter, no interlace
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char c : chunk) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  crc ^= 0xffffffffu;
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\x00\x00\x00\x0d", 4) + chunk;
  for (int s = 24; s >= 0; s -= 8) png.push_back(static_cast<char>((crc >> s) & 0xff));
  return png;
}

TEST(ValidateDataset, RefusesAnImageThatDeclaresMorePixelsThanAFrameMayHaveWithoutDecodingIt) {
  const fs::path dir = ScratchDir("bad_huge_png") / "data";
  Record(dir, 3, /*stereo=*/false, 1);
  std::ofstream(dir / "images/left/000001.png", std::ios::binary | std::ios::trunc)
      << PngHeaderOnly(30000, 30000);  // 900 Mpx in 33 bytes
  for (bool decode : {true, false}) {
    EXPECT_TRUE(HasProblem(
        ValidateDataset(dir, {.decode_images = decode}), "frames.csv", 3,
        {"images/left/000001.png", "declares 30000x30000 px", "more than a frame may have"}))
        << test::Describe(ValidateDataset(dir, {.decode_images = decode}));
  }
  // Swapped in after the dataset was opened: LoadFrame reads the header before decoding.
  const fs::path ok = ScratchDir("huge_png_after_open") / "data";
  Record(ok, 3, /*stereo=*/false, 1);
  const std::unique_ptr<Dataset> d = OpenDataset(ok);
  std::ofstream(ok / "images/left/000002.png", std::ios::binary | std::ios::trunc)
      << PngHeaderOnly(30000, 30000);
  try {
    (void)d->LoadFrame(2);
    ADD_FAILURE() << "a 30000x30000 header was decoded";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("declares 30000x30000 px"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not decoded"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Validator: one test per class of bad input. Line numbers count the header as line 1, so frame i
// is on line i + 2.

TEST(ValidateDataset, ReportsMissingImageAtTheFramesLine) {
  const fs::path dir = MakeBase("bad_missing_image");
  fs::remove(dir / "images/left/000002.png");
  for (bool decode : {true, false}) {
    const auto problems = ValidateDataset(dir, {.decode_images = decode});
    EXPECT_TRUE(HasProblem(problems, "frames.csv", 4,
                           {"left image 'images/left/000002.png'", "is missing"}));
    EXPECT_EQ(problems.size(), 1u) << test::Describe(problems);
  }
}

TEST(ValidateDataset, ReportsCorruptPngWithAndWithoutDecoding) {
  const fs::path dir = MakeBase("bad_corrupt_png");
  std::ofstream(dir / "images/right/000001.png", std::ios::trunc) << "this is not a PNG";
  for (bool decode : {true, false}) {
    EXPECT_TRUE(
        HasProblem(ValidateDataset(dir, {.decode_images = decode}), "frames.csv", 3,
                   {"right image 'images/right/000001.png'", "not a valid PNG", "signature"}));
  }
}

TEST(ValidateDataset, ReportsTruncatedPngOnlyWhenDecoding) {
  const fs::path dir = MakeBase("bad_truncated_png");
  const fs::path png = dir / "images/left/000003.png";
  fs::resize_file(png, fs::file_size(png) / 2);  // header intact, pixel data cut
  EXPECT_TRUE(ValidateDataset(dir, {.decode_images = false}).empty())
      << "the header check reads 33 bytes and cannot see a truncated body";
  EXPECT_TRUE(HasProblem(ValidateDataset(dir), "frames.csv", 5,
                         {"left image 'images/left/000003.png'", "cannot be decoded"}));
}

TEST(ValidateDataset, ReportsCorruptPngHeaderCrc) {
  const fs::path dir = MakeBase("bad_png_crc");
  const fs::path png = dir / "images/left/000000.png";
  std::fstream f(png, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(16 + 3);  // low byte of the width in IHDR
  f.put('\x7f');
  f.close();
  EXPECT_TRUE(HasProblem(ValidateDataset(dir, {.decode_images = false}), "frames.csv", 2,
                         {"not a valid PNG", "CRC"}));
}

TEST(ValidateDataset, ReportsImageSizeThatDiffersFromTheCamera) {
  const fs::path dir = MakeBase("bad_image_size");
  cv::imwrite((dir / "images/right/000001.png").string(), test::SyntheticImage(16, 12, 3, 9));
  for (bool decode : {true, false}) {
    EXPECT_TRUE(HasProblem(ValidateDataset(dir, {.decode_images = decode}), "frames.csv", 3,
                           {"right image", "is 16x12 px, expected 32x24", "camera 'left'"}));
  }
}

TEST(ValidateDataset, ReportsImageOfWrongBitDepth) {
  const fs::path dir = MakeBase("bad_bit_depth");
  cv::Mat deep(kHeightPx, kWidthPx, CV_16UC1, cv::Scalar(1000));
  cv::imwrite((dir / "images/left/000004.png").string(), deep);
  EXPECT_TRUE(HasProblem(ValidateDataset(dir), "frames.csv", 6,
                         {"16-bit gray", "expected an 8-bit gray or RGB PNG"}));
}

TEST(ValidateDataset, ReportsFrameStampsThatDoNotIncrease) {
  const fs::path dir = MakeBase("bad_frame_stamps");
  const fs::path csv = dir / "frames.csv";
  const std::string t2 = test::GetField(csv, 4, 1);
  const std::string t3 = test::GetField(csv, 5, 1);
  test::SetField(csv, 4, 1, t3);
  test::SetField(csv, 5, 1, t2);
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 5,
                         {"stamp_ns " + t2 + " does not increase (previous " + t3 + ")"}));
  EXPECT_EQ(problems.size(), 1u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsRobotStampsThatDoNotIncreaseStrictly) {
  const fs::path dir = MakeBase("bad_robot_stamps");
  const fs::path csv = dir / "robot.csv";
  test::SetField(csv, 6, 0, test::GetField(csv, 5, 0));  // equal stamps are not allowed
  EXPECT_TRUE(HasProblem(ValidateDataset(dir), "robot.csv", 6, {"does not increase"}));
}

TEST(ValidateDataset, AcceptsEqualButReportsDecreasingGroundTruthAndKeypointStamps) {
  const fs::path dir = MakeBase("bad_gt_stamps");
  // Rows 2 and 3 of both tables already share a stamp (same frame): that is allowed.
  ASSERT_EQ(test::GetField(dir / "ground_truth.csv", 2, 0),
            test::GetField(dir / "ground_truth.csv", 3, 0));
  test::SetField(dir / "ground_truth.csv", 6, 0, "5");
  test::SetField(dir / "keypoints.csv", 9, 0, "7");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 6, {"stamp_ns 5 decreases (previous"}));
  EXPECT_TRUE(HasProblem(problems, "keypoints.csv", 9, {"stamp_ns 7 decreases (previous"}));
  EXPECT_EQ(problems.size(), 2u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsAVisibleFractionOutsideZeroToOneAndAnUnknownCamera) {
  const fs::path dir = MakeBase("bad_visibility");
  test::SetField(dir / "visibility.csv", 3, 3, "1.5");
  test::SetField(dir / "visibility.csv", 4, 2, "kitchen");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(
      HasProblem(problems, "visibility.csv", 3, {"visible_fraction 1.5 must be in [0, 1]"}));
  EXPECT_TRUE(HasProblem(problems, "visibility.csv", 4, {"camera 'kitchen' is not a camera name"}));
  EXPECT_EQ(problems.size(), 2u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsNanAndInfInTablesAndYaml) {
  const fs::path dir = MakeBase("bad_nan");
  test::SetField(dir / "robot.csv", 3, 1, "nan");
  test::SetField(dir / "ground_truth.csv", 4, 5, "-inf");
  test::SetField(dir / "keypoints.csv", 2, 5, "NaN");
  test::SetField(dir / "robot.csv", 7, 12, "inf");  // joint q4
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  int k_line = 0;
  for (std::size_t i = 0; i < yaml.size(); ++i) {
    if (yaml[i].find("K: [") != std::string::npos && k_line == 0) {
      k_line = static_cast<int>(i) + 1;
      yaml[i] = "    K: [.nan, 0, 16.1, 0, 233.3, 12.3, 0, 0, 1]";
    }
  }
  ASSERT_GT(k_line, 0);
  test::WriteLines(dir / "dataset.yaml", yaml);
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 3, {"x is nan, expected a finite number"}));
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 7, {"q4 is inf, expected a finite number"}));
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 4, {"z is -inf"}));
  EXPECT_TRUE(HasProblem(problems, "keypoints.csv", 2, {"v_px is NaN"}));
  EXPECT_TRUE(HasProblem(problems, "dataset.yaml", k_line,
                         {"cameras[0].K[0] is .nan, expected a finite number"}));
}

TEST(ValidateDataset, ReportsNonUnitQuaternionsInTablesAndYaml) {
  const fs::path dir = MakeBase("bad_quaternion");
  test::SetField(dir / "ground_truth.csv", 5, 9, "2");  // qw
  test::SetField(dir / "robot.csv", 2, 4, "0.5");       // qx
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  int line = 0;
  for (std::size_t i = 0; i < yaml.size(); ++i) {
    if (yaml[i].find("X_TC:") != std::string::npos) {
      line = static_cast<int>(i) + 1;
      yaml[i] = "    X_TC: [0, 0, 0, 0, 0, 0, 1.00001]";
    }
  }
  test::WriteLines(dir / "dataset.yaml", yaml);
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 5, {"quaternion", "expected 1 within"}));
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 2, {"quaternion", "has norm"}));
  EXPECT_TRUE(
      HasProblem(problems, "dataset.yaml", line, {"cameras[0].X_TC quaternion", "norm 1.00001"}));
}

TEST(ValidateDataset, AcceptsQuaternionWithinToleranceOfUnitNorm) {
  const fs::path dir = MakeBase("quaternion_tolerance");
  test::SetField(dir / "ground_truth.csv", 2, 3, "0");
  for (int c : {4, 5, 6, 7, 8}) test::SetField(dir / "ground_truth.csv", 2, c, "0");
  test::SetField(dir / "ground_truth.csv", 2, 9, "1.0000005");  // |q| - 1 = 5e-7 < 1e-6
  EXPECT_TRUE(ValidateDataset(dir).empty()) << test::Describe(ValidateDataset(dir));
}

TEST(ValidateDataset, ReportsUnknownFormatVersion) {
  const fs::path dir = MakeBase("bad_version");
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  ASSERT_EQ(yaml.at(0), "format_version: 1");
  yaml[0] = "format_version: 2";
  test::WriteLines(dir / "dataset.yaml", yaml);
  const auto problems = ValidateDataset(dir);
  ASSERT_EQ(problems.size(), 1u) << test::Describe(problems);
  EXPECT_TRUE(HasProblem(problems, "dataset.yaml", 1,
                         {"format_version 2 is not known (this reader knows 1)"}));
}

TEST(ValidateDataset, ReportsMissingRequiredKeys) {
  const fs::path dir = MakeBase("bad_missing_key");
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  std::vector<std::string> kept;
  int camera_line = 0;
  for (const std::string& line : yaml) {
    if (line.rfind("name: ", 0) == 0) continue;  // top-level name
    if (line.rfind("    K: ", 0) == 0 && camera_line == 0) {
      camera_line = -1;  // drop the first camera's K
      continue;
    }
    kept.push_back(line);
  }
  test::WriteLines(dir / "dataset.yaml", kept);
  for (std::size_t i = 0; i < kept.size(); ++i) {
    if (kept[i] == "  - name: left") camera_line = static_cast<int>(i) + 1;
  }
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "dataset.yaml", 0, {"missing required key 'name'"}));
  EXPECT_TRUE(
      HasProblem(problems, "dataset.yaml", camera_line, {"cameras[0]: missing required key 'K'"}));
}

TEST(ValidateDataset, ReportsMissingDatasetYamlAndFramesCsv) {
  const fs::path dir = MakeBase("bad_missing_files");
  fs::remove(dir / "dataset.yaml");
  fs::remove(dir / "frames.csv");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "dataset.yaml", 0, {"missing"}));
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 0, {"missing"}));
}

// Reading a device or a FIFO would never end or would block: such files are refused by kind, as
// are symlink loops, before anything opens them for reading.
TEST(ValidateDataset, RefusesFilesThatAreNotRegularWithoutReadingThem) {
  const fs::path dir = MakeBase("bad_not_regular");
  fs::remove(dir / "robot.csv");
  fs::create_symlink("/dev/zero", dir / "robot.csv");
  fs::remove(dir / "keypoints.csv");
  ASSERT_EQ(::mkfifo((dir / "keypoints.csv").c_str(), 0600), 0);
  fs::remove(dir / "ground_truth.csv");
  fs::create_symlink("ground_truth.csv", dir / "ground_truth.csv");
  fs::remove(dir / "images/left/000002.png");
  fs::create_directory(dir / "images/left/000002.png");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 0, {"not a regular file", "character device"}));
  EXPECT_TRUE(HasProblem(problems, "keypoints.csv", 0, {"not a regular file", "FIFO"}));
  // A symlink loop is reported, not taken for an absent optional table.
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 0, {"symlink loop"}));
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 4,
                         {"left image 'images/left/000002.png'", "not a regular file", "folder"}));
  EXPECT_EQ(problems.size(), 4u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsUnknownKeys) {
  const fs::path dir = MakeBase("bad_unknown_key");
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  yaml.push_back("colour: red");
  const int top_line = static_cast<int>(yaml.size());
  int camera_line = 0;
  for (std::size_t i = 0; i < yaml.size(); ++i) {
    if (yaml[i] == "  - name: left") {
      yaml.insert(yaml.begin() + static_cast<std::ptrdiff_t>(i) + 1, "    focal_mm: 8");
      camera_line = static_cast<int>(i) + 2;
      break;
    }
  }
  test::WriteLines(dir / "dataset.yaml", yaml);
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "dataset.yaml", top_line + 1,
                         {"unknown key 'colour'", "expected one of: format_version"}));
  EXPECT_TRUE(
      HasProblem(problems, "dataset.yaml", camera_line, {"cameras[0]: unknown key 'focal_mm'"}));
}

TEST(ValidateDataset, ReportsMalformedRows) {
  const fs::path dir = MakeBase("bad_rows");
  std::vector<std::string> robot = test::ReadLines(dir / "robot.csv");
  robot[3] = robot[3].substr(0, robot[3].rfind(','));  // one column short
  test::WriteLines(dir / "robot.csv", robot);
  test::SetField(dir / "keypoints.csv", 4, 4, "12.5px");
  test::SetField(dir / "frames.csv", 3, 1, "1.5e9");  // stamps are integers
  std::vector<std::string> gt = test::ReadLines(dir / "ground_truth.csv");
  gt[0] = "stamp_ns,object,frame,x,y,z,qw,qx,qy,qz";
  test::WriteLines(dir / "ground_truth.csv", gt);
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 4, {"expected 21 columns", "got 20"}));
  EXPECT_TRUE(HasProblem(problems, "keypoints.csv", 4, {"u_px: expected a number, got '12.5px'"}));
  EXPECT_TRUE(
      HasProblem(problems, "frames.csv", 3, {"stamp_ns: expected an integer, got '1.5e9'"}));
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 1,
                         {"header is", "expected `stamp_ns,object,frame,x,y,z,qx,qy,qz,qw`"}));
}

TEST(ValidateDataset, ReportsEmptyDataset) {
  const fs::path dir = MakeBase("bad_empty");
  test::WriteLines(dir / "frames.csv", {"index,stamp_ns,left,right"});
  const auto problems = ValidateDataset(dir);
  ASSERT_EQ(problems.size(), 1u) << test::Describe(problems);
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 0, {"no frames"}));
}

TEST(ValidateDataset, ReportsGroundTruthObjectOrFrameThatIsNotDeclared) {
  const fs::path dir = MakeBase("bad_gt_names");
  test::SetField(dir / "ground_truth.csv", 3, 1, "ghost");
  test::SetField(dir / "ground_truth.csv", 4, 2, "kitchen");
  test::SetField(dir / "ground_truth.csv", 5, 2, "overview");  // a camera name is fine
  test::SetField(dir / "keypoints.csv", 3, 2, "nowhere");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 3,
                         {"object 'ghost' is not listed in dataset.yaml objects"}));
  EXPECT_TRUE(
      HasProblem(problems, "ground_truth.csv", 4,
                 {"frame 'kitchen' is neither 'world' nor a camera name", "left, overview"}));
  EXPECT_TRUE(HasProblem(problems, "keypoints.csv", 3, {"camera 'nowhere'"}));
  EXPECT_EQ(problems.size(), 3u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsStereoFrameWithoutRightImagePath) {
  const fs::path dir = MakeBase("bad_stereo_right");
  test::SetField(dir / "frames.csv", 4, 3, "");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 4,
                         {"right image path is empty but camera 'left' is stereo"}));
  EXPECT_EQ(problems.size(), 1u) << test::Describe(problems);
}

TEST(ValidateDataset, ReportsImagePathOutsideTheFolder) {
  const fs::path dir = MakeBase("bad_path");
  test::SetField(dir / "frames.csv", 2, 2, "../elsewhere/000000.png");
  test::SetField(dir / "frames.csv", 3, 2, "/tmp/000001.png");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 2, {"must stay inside the dataset folder"}));
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 3, {"must be relative"}));
}

TEST(ValidateDataset, ListsEveryProblemAtOnce) {
  const fs::path dir = MakeBase("bad_several");
  fs::remove(dir / "images/right/000000.png");
  test::SetField(dir / "robot.csv", 10, 2, "nan");
  test::SetField(dir / "ground_truth.csv", 7, 1, "ghost");
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  yaml.push_back("notes: hello");
  test::WriteLines(dir / "dataset.yaml", yaml);
  const auto problems = ValidateDataset(dir);
  EXPECT_EQ(problems.size(), 4u) << test::Describe(problems);
  EXPECT_TRUE(
      HasProblem(problems, "dataset.yaml", static_cast<int>(yaml.size()), {"unknown key 'notes'"}));
  EXPECT_TRUE(HasProblem(problems, "frames.csv", 2, {"right image", "is missing"}));
  EXPECT_TRUE(HasProblem(problems, "robot.csv", 10, {"y is nan"}));
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 7, {"object 'ghost'"}));
}

TEST(ValidateDataset, ReportsFolderThatDoesNotExist) {
  const fs::path dir = ScratchDir("no_such") / "nothing";
  const auto problems = ValidateDataset(dir);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].file, dir.string());
}

TEST(FormatProblem, GivesFileLineAndMessage) {
  EXPECT_EQ(
      FormatProblem({"DIR/frames.csv", 12, "stamp_ns 1000 does not increase (previous 2000)"}),
      "DIR/frames.csv:12: stamp_ns 1000 does not increase (previous 2000)");
  EXPECT_EQ(FormatProblem({"DIR/frames.csv", 0, "no frames"}), "DIR/frames.csv: no frames");
}

// ---------------------------------------------------------------------------------------------
// Reader

TEST(OpenDataset, ThrowsFirstProblemWithCountAndHint) {
  const fs::path dir = MakeBase("open_invalid");
  fs::remove(dir / "images/left/000001.png");
  test::SetField(dir / "robot.csv", 3, 1, "nan");
  try {
    OpenDataset(dir);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    const std::string expected = (dir / "frames.csv").string() +
                                 ":3: left image 'images/left/000001.png' is missing (2 problems; "
                                 "run `vsfix validate " +
                                 dir.string() + "`)";
    EXPECT_EQ(std::string(e.what()), expected);
  }
}

TEST(OpenDataset, LoadFrameThrowsNamingTheImageThatBecameUnreadable) {
  const fs::path dir = MakeBase("open_then_delete");
  const std::unique_ptr<Dataset> d = OpenDataset(dir);
  fs::remove(dir / "images/right/000003.png");
  EXPECT_NO_THROW(d->LoadFrame(2));
  try {
    d->LoadFrame(3);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("images/right/000003.png"), std::string::npos) << e.what();
  }
  EXPECT_THROW(d->LoadFrame(5), core::InputError);
}

}  // namespace
}  // namespace vsfix::datasets
