// SPDX-License-Identifier: GPL-2.0-or-later
// The adapter over ViSP's AprilTag benchmark (Debian package visp-images-data), checked against
// the benchmark's own files: the ground-truth cMo and corners, and the frame convention (X_CO, K)
// by projecting each tag's corners.

#include "vsfix/datasets/visp_apriltag.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>

#include "dataset_test_util.h"
#include "vsfix/core/error.h"
#include "vsfix/datasets/reader.h"
#include "vsfix/datasets/validate.h"
#include "vsfix/datasets/writer.h"
#include "vsfix_test/compare.h"

namespace vsfix::datasets {
namespace {

namespace fs = std::filesystem;
using test::HasProblem;

// The corners files hold sub-pixel corners of the rendered tags. For the classic families
// (tag16h5, tag25h9, tag36h11) the projection of the true pose lands within 1 px of every corner
// (measured worst 0.6 px). For the newer layouts (tagCircle*, tagStandard*, tagCustom*), whose
// black border is a smaller share of the rendered tag, the recorded corners scatter a little more
// (measured worst 1.14 px, one corner of tagCircle49h12/1 out of 160): they get 1.5 px.
constexpr double kClassicCornerTolPx = 1.0;
constexpr double kNewLayoutCornerTolPx = 1.5;
// Projecting with the wrong convention (X_OC instead of X_CO) must miss by far more than that.
constexpr double kWrongConventionMinErrorPx = 20.0;

bool IsClassicFamily(const std::string& object) {
  return object.rfind("tag16h5/", 0) == 0 || object.rfind("tag25h9/", 0) == 0 ||
         object.rfind("tag36h11/", 0) == 0;
}

// Pixel coordinates of the four corners (+-h, +-h, 0) of a tag in its frame O; infinite when a
// corner is behind the camera.
std::vector<Eigen::Vector2d> ProjectTagCorners(const Eigen::Isometry3d& X_CO,
                                               const Eigen::Matrix3d& K, double h) {
  std::vector<Eigen::Vector2d> uv;
  for (const auto& [x, y] : {std::pair{-h, -h}, {h, -h}, {h, h}, {-h, h}}) {
    const Eigen::Vector3d p_C = X_CO * Eigen::Vector3d(x, y, 0.0);
    const Eigen::Vector3d uvw = K * p_C;
    const double inf = std::numeric_limits<double>::infinity();
    uv.push_back(p_C.z() > 0.0 ? Eigen::Vector2d(uvw.x() / uvw.z(), uvw.y() / uvw.z())
                               : Eigen::Vector2d(inf, inf));
  }
  return uv;
}
// The cMo files hold float32 numbers: their rotations are orthonormal to ~1e-7 only, so a copy
// that stores a unit quaternion reproduces them to about that.
constexpr double kImportedPoseTol = 1e-6;

fs::path VispRoot() {
  const char* env = std::getenv("VSFIX_VISP_IMAGES");
  return (env != nullptr && env[0] != '\0') ? DefaultVispAprilTagBenchmarkRoot()
                                            : fs::path(VSFIX_VISP_IMAGES);
}

fs::path BenchmarkFolder() { return VispRoot() / "AprilTag" / "benchmark" / "640x480"; }

#define SKIP_WITHOUT_VISP_DATA()                                                       \
  if (!fs::is_directory(BenchmarkFolder())) {                                          \
    GTEST_SKIP() << BenchmarkFolder().string()                                         \
                 << " not found: install the Debian package visp-images-data (or set " \
                    "VSFIX_VISP_IMAGES to the ViSP-images folder)";                    \
  }

Eigen::Matrix4d ReadMatrixFile(const fs::path& file) {
  std::ifstream in(file);
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) in >> M(r, c);
  }
  EXPECT_TRUE(in) << file;
  return M;
}

const GroundTruthSample* FindGroundTruth(const Dataset& d, const std::string& object) {
  for (const GroundTruthSample& g : d.ground_truth()) {
    if (g.object == object) return &g;
  }
  return nullptr;
}

const ObjectInfo* FindObject(const Dataset& d, const std::string& name) {
  for (const ObjectInfo& o : d.info().objects) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

TEST(VispAprilTagBenchmark, HasEightFramesFortyGroundTruthRowsAndOneCamera) {
  SKIP_WITHOUT_VISP_DATA();
  const auto d = OpenVispAprilTagBenchmark(VispRoot());
  ASSERT_EQ(d->frames().size(), 8u);
  EXPECT_EQ(d->ground_truth().size(), 40u);
  EXPECT_EQ(d->keypoints().size(), 160u);
  EXPECT_EQ(d->info().objects.size(), 40u);
  ASSERT_EQ(d->info().cameras.size(), 1u);
  const CameraInfo& cam = d->info().cameras[0];
  EXPECT_EQ(cam.name, "left");
  EXPECT_EQ(cam.width_px, 640);
  EXPECT_EQ(cam.height_px, 480);
  EXPECT_EQ(cam.K(0, 0), 700.0);
  EXPECT_EQ(cam.K(1, 1), 700.0);
  EXPECT_EQ(cam.K(0, 2), 320.0);
  EXPECT_EQ(cam.K(1, 2), 240.0);
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(d->frames()[i].index, static_cast<std::int64_t>(i));
    EXPECT_EQ(d->frames()[i].stamp, core::Stamp::FromSeconds(static_cast<double>(i)));
  }
  for (const GroundTruthSample& g : d->ground_truth()) EXPECT_EQ(g.frame, "left");
  const ObjectInfo* tag = FindObject(*d, "tag36h11/3");
  ASSERT_NE(tag, nullptr);
  EXPECT_DOUBLE_EQ(tag->params.at("size_m"), 0.25 * 0.8 * 0.5);
  EXPECT_EQ(tag->params.at("id"), 3.0);
}

TEST(VispAprilTagBenchmark, Tag36h11PoseEqualsTheCmoFileNumbers) {
  SKIP_WITHOUT_VISP_DATA();
  const auto d = OpenVispAprilTagBenchmark(VispRoot());
  const GroundTruthSample* g = FindGroundTruth(*d, "tag36h11/0");
  ASSERT_NE(g, nullptr);
  const Eigen::Matrix4d cMo = ReadMatrixFile(BenchmarkFolder() / "cMo_0.txt");
  EXPECT_TRUE(test::MatricesNear(g->X_FO.matrix(), cMo, 0.0));
  EXPECT_EQ(g->frame, "left");
  EXPECT_EQ(d->frames()[3].left_path, "tag36_11_640x480.png");
  EXPECT_EQ(g->stamp, d->frames()[3].stamp);
  const ObjectInfo* obj = FindObject(*d, "tag36h11/0");
  ASSERT_NE(obj, nullptr);
  EXPECT_TRUE(test::PosesNear(obj->X_WO_nominal, g->X_FO, 0.0));
}

TEST(VispAprilTagBenchmark, CornersLieInTheImageAndMatchTheProjectionOfCmo) {
  SKIP_WITHOUT_VISP_DATA();
  const auto d = OpenVispAprilTagBenchmark(VispRoot());
  const Eigen::Matrix3d& K = d->info().cameras[0].K;
  double worst_px = 0.0;
  double worst_classic_px = 0.0;
  double best_wrong_convention_px = std::numeric_limits<double>::infinity();
  std::string worst_tag;
  for (const GroundTruthSample& g : d->ground_truth()) {
    const ObjectInfo* obj = FindObject(*d, g.object);
    ASSERT_NE(obj, nullptr);
    const double h = obj->params.at("size_m") / 2.0;
    const double tol_px = IsClassicFamily(g.object) ? kClassicCornerTolPx : kNewLayoutCornerTolPx;
    // Corners of the tag's black border in the tag frame O (z = 0 plane), projected with X_CO.
    const std::vector<Eigen::Vector2d> projected = ProjectTagCorners(g.X_FO, K, h);
    const std::vector<Eigen::Vector2d> wrong = ProjectTagCorners(g.X_FO.inverse(), K, h);
    int matched = 0;
    std::vector<bool> used(4, false);
    for (const KeypointSample& k : d->keypoints()) {
      if (k.object != g.object || k.stamp != g.stamp) continue;
      ++matched;
      EXPECT_GE(k.u_px, 0.0);
      EXPECT_LT(k.u_px, 640.0);
      EXPECT_GE(k.v_px, 0.0);
      EXPECT_LT(k.v_px, 480.0);
      std::size_t best = 0;
      double best_px = std::numeric_limits<double>::infinity();
      for (std::size_t c = 0; c < 4; ++c) {
        const double e = (projected[c] - Eigen::Vector2d(k.u_px, k.v_px)).norm();
        if (e < best_px) {
          best_px = e;
          best = c;
        }
      }
      EXPECT_FALSE(used[best]) << g.object << ": two corners match the same projected corner";
      used[best] = true;
      EXPECT_LE(best_px, tol_px) << g.object << " corner " << k.index;
      if (IsClassicFamily(g.object)) worst_classic_px = std::max(worst_classic_px, best_px);
      double wrong_px = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector2d& w : wrong) {
        wrong_px = std::min(wrong_px, (w - Eigen::Vector2d(k.u_px, k.v_px)).norm());
      }
      best_wrong_convention_px = std::min(best_wrong_convention_px, wrong_px);
      if (best_px > worst_px) {
        worst_px = best_px;
        worst_tag = g.object;
      }
    }
    EXPECT_EQ(matched, 4) << g.object;
  }
  EXPECT_GT(best_wrong_convention_px, kWrongConventionMinErrorPx);
  std::printf(
      "corner distance, cMo projection vs corners files: worst %.3f px (%s), worst of the classic "
      "families %.3f px; with X_OC instead of X_CO the closest corner is %.1f px off\n",
      worst_px, worst_tag.c_str(), worst_classic_px, best_wrong_convention_px);
}

TEST(VispAprilTagBenchmark, LoadFrameGivesTextured640x480BgrImages) {
  SKIP_WITHOUT_VISP_DATA();
  const auto d = OpenVispAprilTagBenchmark(VispRoot());
  for (std::size_t i = 0; i < d->frames().size(); ++i) {
    const core::ImageFrame f = d->LoadFrame(i);
    EXPECT_EQ(f.left.type(), CV_8UC3);
    EXPECT_EQ(f.left.cols, 640);
    EXPECT_EQ(f.left.rows, 480);
    EXPECT_FALSE(f.is_stereo());
    cv::Scalar mean, stddev;
    cv::meanStdDev(f.left, mean, stddev);
    EXPECT_GT(stddev[0], 10.0) << "frame " << i << " looks blank";
  }
  EXPECT_THROW(d->LoadFrame(8), core::InputError);
}

TEST(VispAprilTagBenchmark, MissingFolderThrowsInputErrorNamingThePathAndPackage) {
  const fs::path root = test::ScratchDir("visp_missing") / "ViSP-images";
  try {
    OpenVispAprilTagBenchmark(root);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((root / "AprilTag" / "benchmark" / "640x480").string()), std::string::npos)
        << what;
    EXPECT_NE(what.find("visp-images-data"), std::string::npos) << what;
  }
}

TEST(VispAprilTagBenchmark, DefaultRootHonoursTheEnvironmentVariable) {
  const char* old = std::getenv("VSFIX_VISP_IMAGES");
  const std::string saved = old != nullptr ? old : "";
  setenv("VSFIX_VISP_IMAGES", "/somewhere/ViSP-images", 1);
  EXPECT_EQ(DefaultVispAprilTagBenchmarkRoot(), fs::path("/somewhere/ViSP-images"));
  unsetenv("VSFIX_VISP_IMAGES");
  EXPECT_EQ(DefaultVispAprilTagBenchmarkRoot(),
            fs::path("/usr/share/visp-images-data/ViSP-images"));
  if (old != nullptr) setenv("VSFIX_VISP_IMAGES", saved.c_str(), 1);
}

// A writable copy of the benchmark folder, laid out as a ViSP-images root.
fs::path CopyBenchmark(const std::string& name) {
  const fs::path root = test::ScratchDir(name) / "ViSP-images";
  const fs::path folder = root / "AprilTag" / "benchmark" / "640x480";
  fs::create_directories(folder);
  for (const auto& e : fs::directory_iterator(BenchmarkFolder())) {
    fs::copy_file(e.path(), folder / e.path().filename());
  }
  return root;
}

std::string OpenError(const fs::path& root) {
  try {
    OpenVispAprilTagBenchmark(root);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(VispAprilTagBenchmark, MalformedFilesThrowNamingFileAndLine) {
  SKIP_WITHOUT_VISP_DATA();
  const fs::path root = CopyBenchmark("visp_malformed");
  const fs::path folder = root / "AprilTag" / "benchmark" / "640x480";
  ASSERT_EQ(OpenError(root), "(no error)");
  const auto edit = [&](const std::string& file, int line, const std::string& text) {
    std::vector<std::string> lines = test::ReadLines(folder / file);
    const std::vector<std::string> original = lines;
    lines.at(static_cast<std::size_t>(line - 1)) = text;
    test::WriteLines(folder / file, lines);
    const std::string error = OpenError(root);
    test::WriteLines(folder / file, original);
    return error;
  };
  const auto has = [](const std::string& error, const std::string& part) {
    return error.find(part) != std::string::npos;
  };
  std::string e = edit("cMo_1.txt", 3, "0.6 -0.4 nan 2.28");
  EXPECT_TRUE(has(e, "cMo_1.txt:3:") && has(e, "finite")) << e;
  e = edit("cMo_2.txt", 2, "-0.6868 -0.7266 0.5 -0.56");
  EXPECT_TRUE(has(e, "cMo_2.txt:1:") && has(e, "orthonormal")) << e;
  e = edit("cMo_3.txt", 4, "0 0 1 1");
  EXPECT_TRUE(has(e, "cMo_3.txt:4:") && has(e, "0 0 0 1")) << e;
  e = edit("cMo_4.txt", 2, "0.46 0.77");
  EXPECT_TRUE(has(e, "cMo_4.txt:2:") && has(e, "expected 4 numbers")) << e;
  e = edit("corners_tag25_09.txt", 6, "12.5");
  EXPECT_TRUE(has(e, "corners_tag25_09.txt:6:") && has(e, "tag id")) << e;
  e = edit("corners_tag41_12.txt", 3, "287.89 abc");
  EXPECT_TRUE(has(e, "corners_tag41_12.txt:3:") && has(e, "'abc'")) << e;
  fs::remove(folder / "tag49_12_640x480.png");
  e = OpenError(root);
  EXPECT_TRUE(has(e, "tag49_12_640x480.png") && has(e, "visp-images-data")) << e;
}

// The imported copy (format v1 folder) and copies of it with one defect each.
class VispImport : public ::testing::Test {
 protected:
  void SetUp() override {
    SKIP_WITHOUT_VISP_DATA();
    adapter_ = OpenVispAprilTagBenchmark(VispRoot());
    parent_ = test::ScratchDir("visp_import");
    imported_ = parent_ / "apriltag_benchmark";
    WriteDataset(*adapter_, imported_, false);
  }

  fs::path Copy(const std::string& name) const {
    const fs::path dir = parent_ / name;
    fs::copy(imported_, dir, fs::copy_options::recursive);
    return dir;
  }

  std::unique_ptr<Dataset> adapter_;
  fs::path parent_;
  fs::path imported_;
};

TEST_F(VispImport, ImportedCopyValidatesAndKeepsTablesAndPixels) {
  const auto problems = ValidateDataset(imported_);
  EXPECT_TRUE(problems.empty()) << test::Describe(problems);
  const auto copy = OpenDataset(imported_);
  ASSERT_EQ(copy->frames().size(), 8u);
  ASSERT_EQ(copy->ground_truth().size(), 40u);
  for (std::size_t i = 0; i < 40; ++i) {
    EXPECT_EQ(copy->ground_truth()[i].object, adapter_->ground_truth()[i].object);
    EXPECT_TRUE(test::PosesNear(copy->ground_truth()[i].X_FO, adapter_->ground_truth()[i].X_FO,
                                kImportedPoseTol));
  }
  ASSERT_EQ(copy->keypoints().size(), adapter_->keypoints().size());
  for (std::size_t i = 0; i < copy->keypoints().size(); ++i) {
    EXPECT_EQ(copy->keypoints()[i].u_px, adapter_->keypoints()[i].u_px);
    EXPECT_EQ(copy->keypoints()[i].v_px, adapter_->keypoints()[i].v_px);
  }
  for (std::size_t i = 0; i < 8; ++i) {
    const cv::Mat a = copy->LoadFrame(i).left;
    const cv::Mat b = adapter_->LoadFrame(i).left;
    ASSERT_EQ(a.type(), b.type());
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0) << "frame " << i;
  }
}

TEST_F(VispImport, CopyWithDeletedImageFailsNamingFramesLine) {
  const fs::path dir = Copy("deleted_image");
  const std::string rel = test::GetField(dir / "frames.csv", 5, 2);
  fs::remove(dir / rel);
  EXPECT_TRUE(HasProblem(ValidateDataset(dir), "frames.csv", 5, {rel, "is missing"}));
  EXPECT_THROW(OpenDataset(dir), core::InputError);
}

TEST_F(VispImport, CopyWithSwappedFrameStampsFailsNamingFramesLine) {
  const fs::path dir = Copy("swapped_stamps");
  const fs::path csv = dir / "frames.csv";
  const std::string t1 = test::GetField(csv, 3, 1);
  const std::string t2 = test::GetField(csv, 4, 1);
  test::SetField(csv, 3, 1, t2);
  test::SetField(csv, 4, 1, t1);
  EXPECT_TRUE(HasProblem(ValidateDataset(dir), "frames.csv", 4,
                         {"stamp_ns " + t1 + " does not increase (previous " + t2 + ")"}));
}

TEST_F(VispImport, CopyWithNanInGroundTruthFailsNamingTheLine) {
  const fs::path dir = Copy("nan_ground_truth");
  test::SetField(dir / "ground_truth.csv", 10, 4, "nan");
  const auto problems = ValidateDataset(dir);
  EXPECT_TRUE(HasProblem(problems, "ground_truth.csv", 10, {"y is nan"}));
  EXPECT_EQ(problems.size(), 1u) << test::Describe(problems);
}

}  // namespace
}  // namespace vsfix::datasets
