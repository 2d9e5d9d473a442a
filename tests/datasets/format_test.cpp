// SPDX-License-Identifier: GPL-2.0-or-later
// Format v1 on disk: write -> read round trips, the validator's problem classes, crash safety of
// the writer and the staging of WriteDataset.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <thread>

#include "dataset_test_util.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/summary.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
#include "vsfix_test/compare.h"

namespace vsfix::datasets {
namespace {

namespace fs = std::filesystem;
using test::HasProblem;
using test::ScratchDir;

// A rotation goes through a quaternion in the file and a matrix in memory; the two conversions
// cost a few ulps, so rotations match to this, everything else exactly.
constexpr double kRotationRoundTripTol = 1e-15;
constexpr int kWidthPx = 32;
constexpr int kHeightPx = 24;
constexpr std::int64_t kFramePeriodNs = 33'333'333;
constexpr std::int64_t kRobotPeriodNs = 1'000'000;

DatasetInfo MakeInfo(bool stereo) {
  std::mt19937 rng(11);
  DatasetInfo info;
  info.name = "synthetic \"round trip\": test";
  info.scenario = "unit_test";
  info.seed = 18446744073709551615ull;  // the largest uint64 survives
  CameraInfo cam;
  cam.name = "left";
  cam.width_px = kWidthPx;
  cam.height_px = kHeightPx;
  cam.K << 700.125, 0.0, 16.1, 0.0, 700.0 / 3.0, 12.3, 0.0, 0.0, 1.0;
  cam.distortion = {0.1, -1.0 / 3.0, 1e-300, 4.9406564584124654e-324, -0.0};
  cam.stereo = stereo;
  if (stereo) cam.X_LR = test::RandomPose(rng);
  cam.X_TC = test::RandomPose(rng);
  info.cameras.push_back(cam);
  CameraInfo overview;
  overview.name = "overview";
  overview.width_px = 64;
  overview.height_px = 48;
  overview.K << 50, 0, 32, 0, 50, 24, 0, 0, 1;
  info.cameras.push_back(overview);
  info.rates_hz = {{"camera", 30.0}, {"robot", 1000.0}, {"ground_truth", 30.0}};
  info.objects.push_back({"board", test::RandomPose(rng), {{"size_m", 0.2}, {"id", 3.0}}});
  info.objects.push_back({"tag36h11/0", test::RandomPose(rng), {}});
  return info;
}

// What was recorded, to compare with what is read back.
struct Recording {
  DatasetInfo info;
  std::vector<core::ImageFrame> frames;
  std::vector<RobotSample> robot;
  std::vector<GroundTruthSample> ground_truth;
  std::vector<KeypointSample> keypoints;
};

RobotSample MakeRobotSample(std::int64_t stamp_ns, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  RobotSample s;
  s.stamp.ns = stamp_ns;
  s.X_WT = test::RandomPose(rng);
  s.q.resize(7);
  for (int j = 0; j < 7; ++j) s.q[j] = u(rng);
  s.q[6] = 1.0 / 3.0;
  core::Vector6d w;
  for (int k = 0; k < 6; ++k) w[k] = u(rng) * 1e-7;
  w[5] = std::numeric_limits<double>::denorm_min();
  s.w_T = w;
  return s;
}

// Records `n` frames (with 5 robot samples per frame, ground truth in world and camera frame and
// 4 keypoints per frame) through DatasetWriter and returns what it wrote.
Recording Record(const fs::path& dir, int n, bool stereo, int channels = 3,
                 ImageFormat images = ImageFormat::kPng) {
  Recording rec;
  rec.info = MakeInfo(stereo);
  std::mt19937 rng(5);
  DatasetWriter writer(dir, rec.info, images);
  for (int i = 0; i < n; ++i) {
    const std::int64_t t = 1'000'000'000 + i * kFramePeriodNs;
    for (int k = 0; k < 5; ++k) {
      rec.robot.push_back(MakeRobotSample(t + k * kRobotPeriodNs, rng));
      writer.AddRobot(rec.robot.back());
    }
    core::ImageFrame frame;
    frame.stamp.ns = t;
    frame.index = i;
    frame.left = test::SyntheticImage(kWidthPx, kHeightPx, channels, 100 + i);
    if (stereo) frame.right = test::SyntheticImage(kWidthPx, kHeightPx, channels, 200 + i);
    writer.AddFrame(frame);
    rec.frames.push_back(frame);
    for (const char* frame_name : {"world", "left"}) {
      rec.ground_truth.push_back({frame.stamp, "board", frame_name, test::RandomPose(rng)});
      writer.AddGroundTruth(rec.ground_truth.back());
    }
    for (int k = 0; k < 4; ++k) {
      rec.keypoints.push_back(
          {frame.stamp, "tag36h11/0", "left", k, 10.1 + k + i * 0.5, 20.0 / 3.0 + k});
      writer.AddKeypoint(rec.keypoints.back());
    }
  }
  writer.Close();
  return rec;
}

// A valid stereo recording of 5 frames in a fresh scratch folder.
fs::path MakeBase(const std::string& name) {
  const fs::path dir = ScratchDir(name) / "data";
  Record(dir, 5, /*stereo=*/true);
  return dir;
}

bool ImagesEqual(const cv::Mat& a, const cv::Mat& b) {
  return a.type() == b.type() && a.size() == b.size() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

void ExpectPoseRoundTrip(const Eigen::Isometry3d& read, const Eigen::Isometry3d& written) {
  EXPECT_EQ(read.translation(), written.translation());
  EXPECT_TRUE(test::MatricesNear(read.linear(), written.linear(), kRotationRoundTripTol));
}

void ExpectSameTables(const Dataset& d, const Recording& rec) {
  // dataset.yaml
  const DatasetInfo& info = d.info();
  EXPECT_EQ(info.format_version, kFormatVersion);
  EXPECT_EQ(info.name, rec.info.name);
  EXPECT_EQ(info.scenario, rec.info.scenario);
  EXPECT_EQ(info.seed, rec.info.seed);
  ASSERT_EQ(info.cameras.size(), rec.info.cameras.size());
  for (std::size_t c = 0; c < info.cameras.size(); ++c) {
    const CameraInfo& a = info.cameras[c];
    const CameraInfo& b = rec.info.cameras[c];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.width_px, b.width_px);
    EXPECT_EQ(a.height_px, b.height_px);
    EXPECT_EQ(a.K, b.K);
    ASSERT_EQ(a.distortion.size(), b.distortion.size());
    for (std::size_t k = 0; k < a.distortion.size(); ++k) {
      EXPECT_EQ(a.distortion[k], b.distortion[k]) << "distortion[" << k << "]";
      EXPECT_EQ(std::signbit(a.distortion[k]), std::signbit(b.distortion[k]));
    }
    EXPECT_EQ(a.stereo, b.stereo);
    ASSERT_EQ(a.X_LR.has_value(), b.X_LR.has_value());
    if (a.X_LR) ExpectPoseRoundTrip(*a.X_LR, *b.X_LR);
    ASSERT_EQ(a.X_TC.has_value(), b.X_TC.has_value());
    if (a.X_TC) ExpectPoseRoundTrip(*a.X_TC, *b.X_TC);
  }
  EXPECT_EQ(info.rates_hz, rec.info.rates_hz);
  ASSERT_EQ(info.objects.size(), rec.info.objects.size());
  for (std::size_t o = 0; o < info.objects.size(); ++o) {
    EXPECT_EQ(info.objects[o].name, rec.info.objects[o].name);
    EXPECT_EQ(info.objects[o].params, rec.info.objects[o].params);
    ExpectPoseRoundTrip(info.objects[o].X_WO_nominal, rec.info.objects[o].X_WO_nominal);
  }
  // The CSV tables.
  ASSERT_EQ(d.frames().size(), rec.frames.size());
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    EXPECT_EQ(d.frames()[i].index, rec.frames[i].index);
    EXPECT_EQ(d.frames()[i].stamp, rec.frames[i].stamp);
  }
  ASSERT_EQ(d.robot().size(), rec.robot.size());
  for (std::size_t i = 0; i < rec.robot.size(); ++i) {
    const RobotSample& a = d.robot()[i];
    const RobotSample& b = rec.robot[i];
    EXPECT_EQ(a.stamp, b.stamp);
    ExpectPoseRoundTrip(a.X_WT, b.X_WT);
    EXPECT_EQ(a.q, b.q) << "robot row " << i;
    ASSERT_TRUE(a.w_T.has_value());
    EXPECT_EQ(*a.w_T, *b.w_T) << "robot row " << i;
  }
  ASSERT_EQ(d.ground_truth().size(), rec.ground_truth.size());
  for (std::size_t i = 0; i < rec.ground_truth.size(); ++i) {
    EXPECT_EQ(d.ground_truth()[i].stamp, rec.ground_truth[i].stamp);
    EXPECT_EQ(d.ground_truth()[i].object, rec.ground_truth[i].object);
    EXPECT_EQ(d.ground_truth()[i].frame, rec.ground_truth[i].frame);
    ExpectPoseRoundTrip(d.ground_truth()[i].X_FO, rec.ground_truth[i].X_FO);
  }
  ASSERT_EQ(d.keypoints().size(), rec.keypoints.size());
  for (std::size_t i = 0; i < rec.keypoints.size(); ++i) {
    const KeypointSample& a = d.keypoints()[i];
    const KeypointSample& b = rec.keypoints[i];
    EXPECT_EQ(a.stamp, b.stamp);
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.camera, b.camera);
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.u_px, b.u_px);
    EXPECT_EQ(a.v_px, b.v_px);
  }
}

// ---------------------------------------------------------------------------------------------
// Round trips

TEST(DatasetWriter, RoundTripGivesIdenticalTablesAndImagesForStereo) {
  const fs::path dir = ScratchDir("round_trip_stereo") / "data";
  const Recording rec = Record(dir, 6, /*stereo=*/true, /*channels=*/3);
  const std::unique_ptr<Dataset> d = OpenDataset(dir);
  ExpectSameTables(*d, rec);
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const core::ImageFrame f = d->LoadFrame(i);
    EXPECT_EQ(f.stamp, rec.frames[i].stamp);
    EXPECT_EQ(f.index, rec.frames[i].index);
    EXPECT_TRUE(ImagesEqual(f.left, rec.frames[i].left)) << "frame " << i << " left";
    EXPECT_TRUE(ImagesEqual(f.right, rec.frames[i].right)) << "frame " << i << " right";
  }
}

TEST(DatasetWriter, RoundTripGivesIdenticalTablesAndImagesForMonoGray) {
  const fs::path dir = ScratchDir("round_trip_mono") / "data";
  const Recording rec = Record(dir, 4, /*stereo=*/false, /*channels=*/1);
  const std::unique_ptr<Dataset> d = OpenDataset(dir);
  ExpectSameTables(*d, rec);
  for (std::size_t i = 0; i < rec.frames.size(); ++i) {
    const core::ImageFrame f = d->LoadFrame(i);
    EXPECT_FALSE(f.is_stereo());
    EXPECT_EQ(f.left.channels(), 1);
    EXPECT_TRUE(ImagesEqual(f.left, rec.frames[i].left)) << "frame " << i;
  }
}

TEST(DatasetWriter, NetpbmRecordingIsLosslessAndValidates) {
  for (const int channels : {1, 3}) {
    const fs::path dir = ScratchDir("netpbm_" + std::to_string(channels)) / "data";
    const Recording rec = Record(dir, 4, /*stereo=*/true, channels, ImageFormat::kNetpbm);
    const char* extension = channels == 1 ? ".pgm" : ".ppm";
    EXPECT_TRUE(fs::exists(dir / (std::string("images/left/000002") + extension)));
    EXPECT_TRUE(ValidateDataset(dir).empty()) << test::Describe(ValidateDataset(dir));
    EXPECT_TRUE(ValidateDataset(dir, {.decode_images = false}).empty());
    const std::unique_ptr<Dataset> d = OpenDataset(dir);
    ExpectSameTables(*d, rec);
    for (std::size_t i = 0; i < rec.frames.size(); ++i) {
      const core::ImageFrame f = d->LoadFrame(i);
      EXPECT_TRUE(ImagesEqual(f.left, rec.frames[i].left)) << "frame " << i << " left";
      EXPECT_TRUE(ImagesEqual(f.right, rec.frames[i].right)) << "frame " << i << " right";
    }
  }
}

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

TEST(DatasetWriter, ImageFormatNamesAreParsedOrRefusedNamingTheField) {
  EXPECT_EQ(ParseImageFormat("png", "f"), ImageFormat::kPng);
  EXPECT_EQ(ParseImageFormat("pgm", "f"), ImageFormat::kNetpbm);
  try {
    ParseImageFormat("jpg", "--record-images");
    ADD_FAILURE() << "jpg (lossy) accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--record-images must be png or pgm, got 'jpg'"),
              std::string::npos)
        << e.what();
  }
}

TEST(DatasetWriter, FreshRecordingValidatesWithAndWithoutDecoding) {
  const fs::path dir = MakeBase("fresh_valid");
  EXPECT_TRUE(ValidateDataset(dir).empty()) << test::Describe(ValidateDataset(dir));
  EXPECT_TRUE(ValidateDataset(dir, {.decode_images = false}).empty());
}

TEST(DatasetWriter, RobotTableWithoutJointsOrWrenchRoundTrips) {
  const fs::path dir = ScratchDir("robot_minimal") / "data";
  DatasetInfo info = MakeInfo(false);
  std::mt19937 rng(3);
  std::vector<RobotSample> written;
  {
    DatasetWriter w(dir, info);
    for (int i = 0; i < 3; ++i) {
      RobotSample s;
      s.stamp.ns = i;
      s.X_WT = test::RandomPose(rng);
      written.push_back(s);
      w.AddRobot(s);
    }
    core::ImageFrame f;
    f.left = test::SyntheticImage(kWidthPx, kHeightPx, 1, 1);
    w.AddFrame(f);
    w.Close();
  }
  EXPECT_EQ(test::ReadLines(dir / "robot.csv").at(0), "stamp_ns,x,y,z,qx,qy,qz,qw");
  const auto d = OpenDataset(dir);
  ASSERT_EQ(d->robot().size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(d->robot()[i].q.size(), 0);
    EXPECT_FALSE(d->robot()[i].w_T.has_value());
    ExpectPoseRoundTrip(d->robot()[i].X_WT, written[i].X_WT);
  }
}

// ---------------------------------------------------------------------------------------------
// The writer refuses what it must not write

TEST(DatasetWriter, RefusesFolderThatExistsAndIsNotEmpty) {
  const fs::path dir = ScratchDir("writer_refuses");
  std::ofstream(dir / "notes.txt") << "keep me";
  EXPECT_THROW({ DatasetWriter w(dir, MakeInfo(false)); }, core::InputError);
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  EXPECT_FALSE(fs::exists(dir / "dataset.yaml"));
}

TEST(DatasetWriter, RefusesInvalidInfoNamingTheField) {
  const fs::path dir = ScratchDir("writer_bad_info") / "data";
  DatasetInfo info = MakeInfo(false);
  info.cameras[0].K(0, 0) = std::numeric_limits<double>::quiet_NaN();
  try {
    DatasetWriter w(dir, info);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras[0].K[0]"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "dataset.yaml"));
}

TEST(DatasetWriter, RefusesBadSamplesAndKeepsTheDatasetValid) {
  const fs::path dir = ScratchDir("writer_bad_samples") / "data";
  DatasetWriter w(dir, MakeInfo(true));
  core::ImageFrame f;
  f.stamp.ns = 100;
  f.left = test::SyntheticImage(kWidthPx, kHeightPx, 1, 1);
  EXPECT_THROW(w.AddFrame(f), core::InputError) << "stereo camera, no right image";
  f.right = test::SyntheticImage(kWidthPx, kHeightPx, 1, 2);
  w.AddFrame(f);
  f.index = 1;
  EXPECT_THROW(w.AddFrame(f), core::InputError) << "same stamp";
  f.stamp.ns = 200;
  f.right = test::SyntheticImage(kWidthPx / 2, kHeightPx, 1, 2);
  EXPECT_THROW(w.AddFrame(f), core::InputError) << "wrong size";
  GroundTruthSample g{f.stamp, "nobody", "world", Eigen::Isometry3d::Identity()};
  EXPECT_THROW(w.AddGroundTruth(g), core::InputError) << "unknown object";
  g.object = "board";
  g.frame = "kitchen";
  EXPECT_THROW(w.AddGroundTruth(g), core::InputError) << "unknown frame";
  g.frame = "world";
  g.X_FO.linear() *= 1.01;
  EXPECT_THROW(w.AddGroundTruth(g), core::InputError) << "not a rotation";
  RobotSample r;
  r.X_WT.translation().x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(w.AddRobot(r), core::InputError) << "infinite translation";
  w.Close();
  EXPECT_THROW(w.AddFrame(f), std::logic_error);
  EXPECT_TRUE(ValidateDataset(dir).empty()) << test::Describe(ValidateDataset(dir));
  EXPECT_EQ(OpenDataset(dir)->frames().size(), 1u);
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

// ---------------------------------------------------------------------------------------------
// Crash safety

// Records frames (and 10 robot samples per frame) as fast as it can, until killed.
[[noreturn]] void RecordUntilKilled(const fs::path& dir) {
  try {
    DatasetInfo info = MakeInfo(true);
    DatasetWriter writer(dir, info);
    std::mt19937 rng(1);
    const cv::Mat left = test::SyntheticImage(kWidthPx, kHeightPx, 3, 1);
    const cv::Mat right = test::SyntheticImage(kWidthPx, kHeightPx, 3, 2);
    for (std::int64_t i = 0; i < 1'000'000; ++i) {
      for (int k = 0; k < 10; ++k) writer.AddRobot(MakeRobotSample(i * 10 + k, rng));
      core::ImageFrame frame;
      frame.index = i;
      frame.stamp.ns = i * 10;
      frame.left = left;
      frame.right = right;
      writer.AddFrame(frame);
      writer.AddGroundTruth({frame.stamp, "board", "left", test::RandomPose(rng)});
    }
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

std::size_t LineCount(const fs::path& file) { return test::ReadLines(file).size(); }

TEST(DatasetWriter, RecordingKilledWithSigkillLeavesValidDatasetOfFramesWritten) {
  // Several kills at different moments, to land in different parts of AddFrame.
  for (int round = 0; round < 4; ++round) {
    const fs::path dir = ScratchDir("killed_" + std::to_string(round)) / "data";
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) RecordUntilKilled(dir);
    const std::size_t wanted_frames = 5 + 7 * static_cast<std::size_t>(round);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while ((!fs::exists(dir / "frames.csv") || LineCount(dir / "frames.csv") < wanted_frames + 1) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the recorder stopped before it was killed";
    const auto problems = ValidateDataset(dir);
    EXPECT_TRUE(problems.empty()) << "round " << round << test::Describe(problems);
    const std::unique_ptr<Dataset> d = OpenDataset(dir);
    EXPECT_GE(d->frames().size(), wanted_frames);
    for (std::size_t i = 0; i < d->frames().size(); ++i) {
      EXPECT_EQ(d->frames()[i].index, static_cast<std::int64_t>(i));
    }
    // Robot rows are flushed at each frame: at least those before the last frame are there.
    EXPECT_GE(d->robot().size(), 10 * d->frames().size());
    EXPECT_NO_THROW(d->LoadFrame(d->frames().size() - 1));
    std::printf("round %d: killed after %zu frames, %zu robot rows, %zu ground-truth rows\n", round,
                d->frames().size(), d->robot().size(), d->ground_truth().size());
  }
}

TEST(DatasetWriter, DestroyedWithoutCloseLeavesValidDatasetWithBufferedRows) {
  const fs::path dir = ScratchDir("no_close") / "data";
  std::mt19937 rng(2);
  {
    DatasetWriter writer(dir, MakeInfo(false));
    for (int i = 0; i < 3; ++i) {
      core::ImageFrame f;
      f.index = i;
      f.stamp.ns = 1000 * i;
      f.left = test::SyntheticImage(kWidthPx, kHeightPx, 3, static_cast<unsigned>(i));
      writer.AddFrame(f);
      for (int k = 0; k < 4; ++k) writer.AddRobot(MakeRobotSample(1000 * i + k, rng));
    }
    // The last 4 robot rows are still buffered here.
  }
  EXPECT_TRUE(ValidateDataset(dir).empty()) << test::Describe(ValidateDataset(dir));
  const auto d = OpenDataset(dir);
  EXPECT_EQ(d->frames().size(), 3u);
  EXPECT_EQ(d->robot().size(), 12u);
}

// ---------------------------------------------------------------------------------------------
// WriteDataset

// Delegates to a real dataset but fails to load frame `fail_at`.
class FailingDataset final : public Dataset {
 public:
  FailingDataset(const Dataset& inner, std::size_t fail_at) : inner_(inner), fail_at_(fail_at) {}
  const DatasetInfo& info() const override { return inner_.info(); }
  const std::vector<FrameRecord>& frames() const override { return inner_.frames(); }
  const std::vector<RobotSample>& robot() const override { return inner_.robot(); }
  const std::vector<GroundTruthSample>& ground_truth() const override {
    return inner_.ground_truth();
  }
  const std::vector<KeypointSample>& keypoints() const override { return inner_.keypoints(); }
  core::ImageFrame LoadFrame(std::size_t i) const override {
    if (i == fail_at_) throw core::InputError("simulated failure at frame " + std::to_string(i));
    return inner_.LoadFrame(i);
  }

 private:
  const Dataset& inner_;
  std::size_t fail_at_;
};

std::vector<std::string> Listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    names.push_back(fs::relative(e.path(), dir).string() + " " +
                    (e.is_regular_file() ? std::to_string(e.file_size()) : "dir"));
  }
  std::sort(names.begin(), names.end());
  return names;
}

bool HasStagingFolder(const fs::path& parent) {
  for (const auto& e : fs::directory_iterator(parent)) {
    if (e.path().filename().string().find(".partial-") != std::string::npos) return true;
  }
  return false;
}

TEST(WriteDataset, CopyValidatesAndHasTheSameTablesAndImages) {
  const fs::path src_dir = MakeBase("copy_src");
  const fs::path dst = ScratchDir("copy_dst") / "copy";
  const auto src = OpenDataset(src_dir);
  std::vector<std::pair<std::size_t, std::size_t>> calls;
  WriteDataset(*src, dst, false,
               [&](std::size_t done, std::size_t total) { calls.emplace_back(done, total); });
  EXPECT_TRUE(ValidateDataset(dst).empty()) << test::Describe(ValidateDataset(dst));
  EXPECT_FALSE(HasStagingFolder(dst.parent_path()));
  ASSERT_EQ(calls.size(), 5u);
  EXPECT_EQ(calls.back(), std::make_pair(std::size_t{5}, std::size_t{5}));
  const auto copy = OpenDataset(dst);
  // Tables without rotations are byte-identical; rotations go matrix -> quaternion once more, so
  // their last digit may move (kRotationRoundTripTol).
  EXPECT_EQ(test::ReadLines(dst / "frames.csv"), test::ReadLines(src_dir / "frames.csv"));
  EXPECT_EQ(test::ReadLines(dst / "keypoints.csv"), test::ReadLines(src_dir / "keypoints.csv"));
  ASSERT_EQ(copy->robot().size(), src->robot().size());
  for (std::size_t i = 0; i < src->robot().size(); ++i) {
    EXPECT_EQ(copy->robot()[i].stamp, src->robot()[i].stamp);
    EXPECT_EQ(copy->robot()[i].q, src->robot()[i].q);
    EXPECT_EQ(*copy->robot()[i].w_T, *src->robot()[i].w_T);
    ExpectPoseRoundTrip(copy->robot()[i].X_WT, src->robot()[i].X_WT);
  }
  ASSERT_EQ(copy->ground_truth().size(), src->ground_truth().size());
  for (std::size_t i = 0; i < src->ground_truth().size(); ++i) {
    ExpectPoseRoundTrip(copy->ground_truth()[i].X_FO, src->ground_truth()[i].X_FO);
  }
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_TRUE(ImagesEqual(copy->LoadFrame(i).left, src->LoadFrame(i).left));
    EXPECT_TRUE(ImagesEqual(copy->LoadFrame(i).right, src->LoadFrame(i).right));
  }
}

TEST(WriteDataset, FailureLeavesExistingDirUntouchedAndNoStagingFolder) {
  const fs::path src_dir = MakeBase("fail_src");
  const fs::path parent = ScratchDir("fail_dst");
  const fs::path dst = parent / "data";
  fs::create_directories(dst);
  std::ofstream(dst / "old.txt") << "the previous dataset";
  const std::vector<std::string> before = Listing(dst);
  const auto src = OpenDataset(src_dir);
  const FailingDataset failing(*src, 2);
  EXPECT_THROW(WriteDataset(failing, dst, /*overwrite=*/true), core::InputError);
  EXPECT_EQ(Listing(dst), before);
  EXPECT_FALSE(HasStagingFolder(parent));
  // Without the old folder: nothing appears.
  const fs::path fresh = parent / "fresh";
  EXPECT_THROW(WriteDataset(failing, fresh, false), core::InputError);
  EXPECT_FALSE(fs::exists(fresh));
  EXPECT_FALSE(HasStagingFolder(parent));
}

TEST(WriteDataset, RefusesNonEmptyDirWithoutOverwriteAndReplacesItWithOverwrite) {
  const fs::path src_dir = MakeBase("replace_src");
  const fs::path parent = ScratchDir("replace_dst");
  const fs::path dst = parent / "data";
  fs::create_directories(dst);
  std::ofstream(dst / "old.txt") << "the previous dataset";
  const auto src = OpenDataset(src_dir);
  EXPECT_THROW(WriteDataset(*src, dst, /*overwrite=*/false), core::InputError);
  EXPECT_TRUE(fs::exists(dst / "old.txt"));
  WriteDataset(*src, dst.string() + "/", /*overwrite=*/true);  // a trailing slash is fine
  EXPECT_FALSE(fs::exists(dst / "old.txt"));
  EXPECT_TRUE(ValidateDataset(dst).empty()) << test::Describe(ValidateDataset(dst));
  EXPECT_FALSE(HasStagingFolder(parent));
  EXPECT_EQ(std::distance(fs::directory_iterator(parent), fs::directory_iterator()), 1);
}

// ---------------------------------------------------------------------------------------------
// Summary

TEST(Summarize, MeasuresRatesAndCountsFromTheTables) {
  const fs::path dir = MakeBase("summary");
  const DatasetSummary s = Summarize(*OpenDataset(dir));
  EXPECT_EQ(s.format_version, 1);
  EXPECT_EQ(s.name, MakeInfo(true).name);
  EXPECT_EQ(s.frames, 5u);
  EXPECT_EQ(s.robot_samples, 25u);
  EXPECT_EQ(s.ground_truth_samples, 10u);
  EXPECT_EQ(s.keypoints, 20u);
  constexpr double kRateTolHz = 1e-6;
  EXPECT_NEAR(s.camera_rate_hz, 1e9 / kFramePeriodNs, kRateTolHz);
  // 5 samples 1 ms apart per frame: 24 intervals over 4 frame periods + 4 ms.
  EXPECT_NEAR(s.robot_rate_hz, 24.0 / ((4 * kFramePeriodNs + 4 * kRobotPeriodNs) * 1e-9),
              kRateTolHz);
  EXPECT_NEAR(s.duration_s, (4 * kFramePeriodNs + 4 * kRobotPeriodNs) * 1e-9, 1e-12);
  EXPECT_EQ(s.cameras, (std::vector<std::string>{"left 32x24 stereo", "overview 64x48 mono"}));
  EXPECT_EQ(s.objects, (std::vector<std::string>{"board", "tag36h11/0"}));
}

}  // namespace
}  // namespace vsfix::datasets
