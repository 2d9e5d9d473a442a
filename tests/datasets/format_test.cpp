// SPDX-License-Identifier: GPL-2.0-or-later
// Format v1 on disk: write -> read round trips, crash safety of the writer, the staging of
// WriteDataset and the summary.
#include "format_fixtures.h"

namespace vsfix::datasets {
namespace {

using namespace format_test;
namespace fs = std::filesystem;
using test::HasProblem;
using test::ScratchDir;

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
  const std::vector<VisibilitySample>& visibility() const override { return inner_.visibility(); }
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
  EXPECT_EQ(test::ReadLines(dst / "visibility.csv"), test::ReadLines(src_dir / "visibility.csv"));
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

// ---------------------------------------------------------------------------------------------
// Streams and recordings without cameras (a hydraulic trial: a haptic master and an arm, no
// images)

DatasetInfo StreamInfo() {
  DatasetInfo info;
  info.name = "streams";
  info.scenario = "unit_test";
  info.streams = {{"master", {"x_m", "v_m_per_s", "done"}}, {"valve", {"u"}}};
  return info;
}

TEST(DatasetWriter, StreamsOfACameraLessRecordingRoundTripExactly) {
  const fs::path dir = ScratchDir("streams") / "data";
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  std::vector<double> written;
  {
    DatasetWriter w(dir, StreamInfo());
    for (int i = 0; i < 2000; ++i) {  // past one 64 KiB flush
      const double row[] = {u(rng), u(rng) * 1e-9, i == 1999 ? 1.0 : 0.0};
      written.insert(written.end(), std::begin(row), std::end(row));
      w.AddStreamRow("master", core::Stamp::FromNanoseconds(1'000'000LL * i), row, 3);
    }
    const double one = -0.0;
    w.AddStreamRow("valve", core::Stamp::FromNanoseconds(7), &one, 1);
    // A frame needs a camera; a row must have the stream's columns, a later stamp, finite values
    // and a declared name.
    core::ImageFrame f;
    f.left = test::SyntheticImage(kWidthPx, kHeightPx, 1, 1);
    EXPECT_THROW(w.AddFrame(f), core::InputError);
    const double two[] = {1.0, 2.0};
    EXPECT_THROW(w.AddStreamRow("master", core::Stamp::FromNanoseconds(1LL << 40), two, 2),
                 core::InputError);
    const double three[] = {1.0, std::nan(""), 0.0};
    EXPECT_THROW(w.AddStreamRow("master", core::Stamp::FromNanoseconds(1LL << 40), three, 3),
                 core::InputError);
    EXPECT_THROW(w.AddStreamRow("valve", core::Stamp::FromNanoseconds(7), &one, 1),
                 core::InputError);
    EXPECT_THROW(w.AddStreamRow("ghost", core::Stamp::FromNanoseconds(9), &one, 1),
                 core::InputError);
    w.Close();
  }
  EXPECT_EQ(test::ReadLines(dir / "streams" / "master.csv").at(0), "stamp_ns,x_m,v_m_per_s,done");
  const std::vector<Problem> problems = ValidateDataset(dir);
  EXPECT_TRUE(problems.empty()) << test::Describe(problems);
  const auto d = OpenDataset(dir);
  EXPECT_TRUE(d->frames().empty());
  EXPECT_TRUE(d->info().cameras.empty());
  ASSERT_EQ(d->streams().size(), 2u);
  const StreamTable& master = d->streams().at("master");
  ASSERT_EQ(master.rows(), 2000u);
  EXPECT_EQ(master.values, written);  // exactly: the shortest form that parses back
  EXPECT_EQ(master.stamps[1999].ns, 1'999'000'000LL);
  EXPECT_EQ(master.Column("done", "x"), 2u);
  EXPECT_THROW(master.Column("ghost", "x"), core::InputError);
  EXPECT_TRUE(std::signbit(d->streams().at("valve").values.at(0)));
  const DatasetSummary s = Summarize(*d);
  ASSERT_EQ(s.streams.size(), 2u);
  EXPECT_EQ(s.streams[0], "master: 2000 rows x 3 columns");
  EXPECT_NEAR(s.duration_s, 1.999, 1e-12);
}

TEST(ValidateDataset, ReportsStreamProblemsWithFileAndLine) {
  const fs::path dir = ScratchDir("bad_streams") / "data";
  {
    DatasetWriter w(dir, StreamInfo());
    for (int i = 0; i < 3; ++i) {
      const double row[] = {1.0 * i, 2.0, 0.0};
      w.AddStreamRow("master", core::Stamp::FromNanoseconds(10 * i), row, 3);
    }
    w.Close();
  }
  // A stamp that does not increase, a NaN, a row short of a column; the other stream missing.
  test::WriteLines(dir / "streams" / "master.csv",
                   {"stamp_ns,x_m,v_m_per_s,done", "0,1,2,0", "0,1,2,0", "20,nan,2,0", "30,1,2"});
  fs::remove(dir / "streams" / "valve.csv");
  const std::vector<Problem> problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "master.csv", 3, {"stamp_ns 0 does not increase"}))
      << test::Describe(problems);
  EXPECT_TRUE(HasProblem(problems, "master.csv", 4, {"x_m is nan", "expected a finite number"}))
      << test::Describe(problems);
  EXPECT_TRUE(HasProblem(problems, "master.csv", 5, {"expected 4 columns"}))
      << test::Describe(problems);
  EXPECT_TRUE(HasProblem(problems, "valve.csv", 0, {"missing", "declares stream 'valve'"}))
      << test::Describe(problems);
}

TEST(ValidateDataset, RefusesStreamNamesThatAreNotPlainFileNamesAndFramesWithoutACamera) {
  const fs::path dir = ScratchDir("bad_stream_names") / "data";
  {
    DatasetWriter w(dir, StreamInfo());
    w.Close();
  }
  // A name that would leave streams/, a column named like the stamp, a repeated column.
  std::vector<std::string> yaml = test::ReadLines(dir / "dataset.yaml");
  for (std::string& line : yaml) {
    if (line.find("master:") != std::string::npos) line = "  ../escape: [x, x, stamp_ns]";
    if (line.find("valve:") != std::string::npos) line = "  valve: [u, u]\n  probe: [stamp_ns]";
  }
  test::WriteLines(dir / "dataset.yaml", yaml);
  // A frame although no camera is declared.
  test::WriteLines(dir / "frames.csv", {"index,stamp_ns,left,right", "0,0,images/left/0.png,"});
  const std::vector<Problem> problems = ValidateDataset(dir);
  bool escape = false, repeat = false, frames = false, stamp = false;
  for (const Problem& p : problems) {
    stamp = stamp || p.message.find("streams.probe[0] 'stamp_ns' must be") != std::string::npos;
    escape = escape || p.message.find("'../escape' must be 1-64 lower-case") != std::string::npos;
    repeat = repeat || p.message.find("repeats column 'u'") != std::string::npos;
    frames = frames || p.message.find("declares no camera") != std::string::npos;
  }
  EXPECT_TRUE(escape) << test::Describe(problems);
  EXPECT_TRUE(repeat) << test::Describe(problems);
  EXPECT_TRUE(frames) << test::Describe(problems);
  EXPECT_TRUE(stamp) << test::Describe(problems);
  // The writer refuses the same names before writing anything.
  DatasetInfo bad = StreamInfo();
  bad.streams = {{"../escape", {"x"}}};
  EXPECT_THROW(DatasetWriter(ScratchDir("bad_stream_writer") / "data", bad), core::InputError);
  EXPECT_FALSE(fs::exists(ScratchDir("bad_stream_writer") / "data" / "dataset.yaml"));
}

}  // namespace
}  // namespace vsfix::datasets
