// SPDX-License-Identifier: GPL-2.0-or-later
#include "vsfix/core/report.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "vsfix/core/error.h"
#include "vsfix/core/file_io.h"
#include "vsfix_test/compare.h"
#include "vsfix_test/input_error.h"

namespace vsfix::core {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<std::string> FilesIn(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  return names;
}

TEST(Figures, DottedKeysBecomeNestedObjects) {
  Figures f;
  f.Set("frames", 300);
  f.Set("duration_s", 2.5);
  f.Set("connector.lateral_rms_m", 1.0 / 3.0);
  f.Set("connector.angle.max_rad", 0.1);
  f.Set("connector.seen", true);
  f.Set("scenario", "peg_in_hole");
  f.Set("samples", std::size_t{7});
  f.Set("errors_m", std::vector<double>{0.5, -1e-9});
  f.Set("cameras", std::vector<std::string>{"left", "right"});

  const json j = json::parse(f.ToJson());
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.size(), 7u) << j.dump();  // frames, duration_s, connector, scenario, samples, ...
  EXPECT_TRUE(j["frames"].is_number_integer());
  EXPECT_EQ(j["frames"].get<std::int64_t>(), 300);
  EXPECT_EQ(j["samples"].get<std::int64_t>(), 7);
  EXPECT_EQ(j["duration_s"].get<double>(), 2.5);
  ASSERT_TRUE(j["connector"].is_object());
  EXPECT_EQ(j["connector"].size(), 3u);
  // Numbers survive the text exactly (round-trip precision), not to a few digits.
  EXPECT_EQ(j["connector"]["lateral_rms_m"].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j["connector"]["angle"]["max_rad"].get<double>(), 0.1);
  EXPECT_TRUE(j["connector"]["seen"].get<bool>());
  EXPECT_EQ(j["scenario"].get<std::string>(), "peg_in_hole");
  EXPECT_EQ(j["errors_m"].get<std::vector<double>>(), (std::vector<double>{0.5, -1e-9}));
  EXPECT_EQ(j["cameras"].get<std::vector<std::string>>(),
            (std::vector<std::string>{"left", "right"}));

  EXPECT_TRUE(f.Has("connector.angle.max_rad"));
  EXPECT_FALSE(f.Has("connector")) << "a section is not a figure";
  EXPECT_EQ(std::get<std::int64_t>(f.Get("frames")), 300);
}

TEST(Figures, SetKeepsTheKindOfTheValue) {
  Figures f;
  f.Set("double", 2.5);
  f.Set("float", 0.5f);
  f.Set("bool", true);
  f.Set("int", 3);
  f.Set("int64", std::int64_t{1} << 40);
  f.Set("uint32", std::uint32_t{7});
  f.Set("size", std::size_t{9});
  f.Set("text", "abc");
  f.Set("string", std::string("def"));
  EXPECT_TRUE(std::holds_alternative<double>(f.Get("double")));
  EXPECT_TRUE(std::holds_alternative<double>(f.Get("float")));
  EXPECT_TRUE(std::holds_alternative<bool>(f.Get("bool")));
  EXPECT_EQ(std::get<std::int64_t>(f.Get("int")), 3);
  EXPECT_EQ(std::get<std::int64_t>(f.Get("int64")), std::int64_t{1} << 40);
  EXPECT_EQ(std::get<std::int64_t>(f.Get("uint32")), 7);
  EXPECT_EQ(std::get<std::int64_t>(f.Get("size")), 9);
  EXPECT_EQ(std::get<std::string>(f.Get("text")), "abc");
  EXPECT_EQ(std::get<std::string>(f.Get("string")), "def");
  const json j = json::parse(f.ToJson());
  EXPECT_TRUE(j["bool"].is_boolean()) << j.dump();
  EXPECT_TRUE(j["double"].is_number_float()) << j.dump();
}

TEST(Figures, NonFiniteNumbersAreWrittenAsNull) {
  Figures f;
  f.Set("nan", kNaN);
  f.Set("inf", -kInf);
  f.Set("series", std::vector<double>{1.0, kNaN, kInf});
  const std::string text = f.ToJson();
  const json j = json::parse(text);  // NaN as a bare token would not parse
  EXPECT_TRUE(j["nan"].is_null()) << text;
  EXPECT_TRUE(j["inf"].is_null()) << text;
  ASSERT_EQ(j["series"].size(), 3u);
  EXPECT_EQ(j["series"][0].get<double>(), 1.0);
  EXPECT_TRUE(j["series"][1].is_null()) << text;
  EXPECT_TRUE(j["series"][2].is_null()) << text;
}

TEST(Figures, AFigureCannotAlsoBeASection) {
  Figures f;
  f.Set("a", 1);
  try {
    f.Set("a.b", 2);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'a.b'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("'a'"), std::string::npos) << msg;
  }
  Figures g;
  g.Set("x.y.z", 1);
  EXPECT_THROW(g.Set("x.y", 2), InputError) << "the reverse order conflicts too";
  EXPECT_THROW(g.Set("x", 2), InputError);
  // Shared prefixes that are not whole parts do not conflict, and a figure can be replaced.
  EXPECT_NO_THROW(g.Set("x.yz", 3));
  EXPECT_NO_THROW(g.Set("xy", 4));
  EXPECT_NO_THROW(g.Set("x.y.z", 5));
  EXPECT_EQ(std::get<std::int64_t>(g.Get("x.y.z")), 5);
  for (const char* bad : {"", ".a", "a.", "a..b"}) {
    EXPECT_THROW(g.Set(bad, 1), InputError) << "'" << bad << "'";
  }
  EXPECT_EQ(json::parse(g.ToJson())["x"]["yz"].get<std::int64_t>(), 3);
}

TEST(Figures, WriteJsonWritesTheWholeTextAndLeavesNoTempFile) {
  const std::filesystem::path dir = vsfix::test::ScratchDir("report_write_json");
  const std::filesystem::path path = dir / "figures.json";
  Figures f;
  f.Set("run.frames", 12);
  f.WriteJson(path);
  EXPECT_EQ(ReadFile(path), f.ToJson());
  EXPECT_EQ(FilesIn(dir), (std::vector<std::string>{"figures.json"}));

  f.Set("run.duration_s", 0.4);  // overwriting an existing file
  f.WriteJson(path);
  EXPECT_EQ(ReadFile(path), f.ToJson());
  EXPECT_EQ(FilesIn(dir), (std::vector<std::string>{"figures.json"}));
}

TEST(Figures, WriteJsonIntoAMissingFolderNamesThePath) {
  const std::filesystem::path dir = vsfix::test::ScratchDir("report_missing_folder");
  const std::filesystem::path path = dir / "not_there" / "figures.json";
  Figures f;
  f.Set("a", 1);
  try {
    f.WriteJson(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_TRUE(FilesIn(dir).empty());
}

TEST(ReadFile, ReadsRegularFilesUpToTheLimitAndRefusesTheRestByKind) {
  const fs::path dir = test::ScratchDir("read_file");
  const fs::path file = dir / "ten.txt";
  WriteFileAtomic(file, "0123456789");
  EXPECT_EQ(ReadFile(file, 10), "0123456789");
  const std::string big = test::InputErrorOf([&] { (void)ReadFile(file, 9); });
  EXPECT_NE(big.find(file.string() + ": is 10 bytes, more than the limit of 9"), std::string::npos)
      << big;
  EXPECT_NE(test::InputErrorOf([&] { (void)ReadFile("/dev/zero"); }).find("character device"),
            std::string::npos);
  EXPECT_NE(test::InputErrorOf([&] { (void)ReadFile(dir); }).find("a folder"), std::string::npos);
  EXPECT_NE(test::InputErrorOf([&] { (void)ReadFile(dir / "none"); }).find("no such file"),
            std::string::npos);
  fs::remove(dir / "loop");
  fs::create_symlink("loop", dir / "loop");
  EXPECT_EQ(NonRegularFileKind(dir / "loop"), "a symlink loop");
  EXPECT_EQ(NonRegularFileKind(file), "");
}

TEST(WriteFileAtomic, AConcurrentReaderSeesTheOldOrTheNewFileNeverAPart) {
  // Two large contents written alternately while another thread reads the file: with a temp file
  // and a rename, every read is one of the two in full. (A direct rewrite would show empty or
  // truncated files here.)
  constexpr int kWrites = 40;
  const std::filesystem::path dir = vsfix::test::ScratchDir("report_atomic");
  const std::filesystem::path path = dir / "figures.json";
  const std::string a(1 << 18, 'a');
  const std::string b(1 << 18, 'b');
  WriteFileAtomic(path, a);

  std::atomic<bool> done{false};
  std::atomic<int> reads{0};
  std::atomic<int> torn{0};
  std::thread reader([&] {
    while (!done.load()) {
      try {
        const std::string seen = ReadFile(path);
        if (seen != a && seen != b) ++torn;
      } catch (const InputError&) {
        ++torn;  // the path must exist at every instant
      }
      ++reads;
    }
  });
  for (int i = 0; i < kWrites; ++i) WriteFileAtomic(path, i % 2 == 0 ? b : a);
  // However the threads were scheduled, the reader has checked something.
  while (reads.load() < 2) std::this_thread::yield();
  done = true;
  reader.join();
  EXPECT_EQ(torn.load(), 0) << "of " << reads.load() << " reads";
  EXPECT_EQ(ReadFile(path), a);  // the last write (i = kWrites - 1 is odd)
  EXPECT_EQ(FilesIn(dir), (std::vector<std::string>{"figures.json"}));
}

TEST(WriteFileAtomic, WritesIntoADeviceOrAFifoAndNeverReplacesIt) {
  // `--json /dev/null` must not turn /dev/null into a regular file (a rename over it would: as
  // root, for every later user of the machine).
  WriteFileAtomic("/dev/null", "{}\n");
  EXPECT_EQ(NonRegularFileKind("/dev/null"), "a character device");
  // A FIFO with a reader: written in place, still a FIFO, the reader gets the content.
  const std::filesystem::path dir = vsfix::test::ScratchDir("report_fifo");
  const std::filesystem::path fifo = dir / "figures.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] {
    std::ifstream in(fifo);
    got.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  });
  // The reader's open may come after the write's: retry the refused write until it has one.
  bool written = false;
  std::string refused;
  for (int i = 0; i < 5000 && !written; ++i) {
    try {
      WriteFileAtomic(fifo, "{\"a\": 1}\n");
      written = true;
    } catch (const InputError& e) {
      refused = e.what();
      if (refused.find("a FIFO nobody reads") == std::string::npos) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  if (!written) {  // release the reader's open, which waits for a writer
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
    if (fd >= 0) ::close(fd);
  }
  reader.join();
  EXPECT_TRUE(written) << refused;
  EXPECT_EQ(got, "{\"a\": 1}\n");
  EXPECT_EQ(NonRegularFileKind(fifo), "a FIFO");
  // A folder is refused in one line, and left as it was.
  const std::string folder = test::InputErrorOf([&] { WriteFileAtomic(dir, "x"); });
  EXPECT_NE(folder.find(dir.string() + ": cannot write over a folder"), std::string::npos)
      << folder;
  EXPECT_TRUE(std::filesystem::is_directory(dir));
  // Another device is no output: refused (as root, JSON into /dev/watchdog or /dev/mem would do
  // harm), and left a device.
  const std::string zero = test::InputErrorOf([&] { WriteFileAtomic("/dev/zero", "x"); });
  EXPECT_NE(zero.find("/dev/zero: is a character device; vsfix writes into /dev/null, a terminal"),
            std::string::npos)
      << zero;
  // A symlink to a file: the file is replaced, the link stays a link.
  const std::filesystem::path file = dir / "real.json", link = dir / "link.json";
  WriteFileAtomic(file, "old");
  std::filesystem::create_symlink(file, link);
  WriteFileAtomic(link, "new");
  EXPECT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_EQ(ReadFile(file), "new");
}

}  // namespace
}  // namespace vsfix::core
