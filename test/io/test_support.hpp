// Helpers shared by the I/O tests: a scratch folder per test, small files, running the CLI.
#pragma once

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace lava_test {

/// The bundled DEM's ESRI ASCII copy (NAD27 / UTM 10N, 30 m cells; data/README.md).
inline const std::string kBundledAsc =
    std::string(LAVA_SOURCE_DIR) + "/data/mount_st_helens_1980_30m/mount_st_helens_30m_crop_nodata_free.asc";

namespace fs = std::filesystem;

/// A fresh folder named for the running test (and the process, so parallel ctest runs do not collide),
/// removed on destruction.
class ScratchDir {
 public:
  ScratchDir() {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "lava_io_";
    if (info) name += std::string(info->test_suite_name()) + "_" + info->name() + "_";
    name += std::to_string(::getpid()) + "_" + std::to_string(counter++);
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = fs::path(::testing::TempDir()) / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

 private:
  fs::path path_;
};

inline std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct CommandResult {
  int status = -1;  ///< exit status; -1 when the command did not exit normally
  std::string out, err;
};

/// Runs `args` (already quoted) after the lava_sim binary, capturing stdout and stderr into `dir`.
inline CommandResult runLavaSim(const std::string& args, const ScratchDir& dir) {
  const std::string out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string cmd = "'" + std::string(LAVA_SIM_EXE) + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int rc = std::system(cmd.c_str());
  CommandResult r;
  if (rc != -1 && WIFEXITED(rc)) r.status = WEXITSTATUS(rc);
  r.out = readText(out);
  r.err = readText(err);
  return r;
}

inline std::string quote(const std::string& s) { return "'" + s + "'"; }

/// The number after `"key":` in a JSON text; NaN for null; fails the test when the key is missing.
inline double jsonNumber(const std::string& json, const std::string& key) {
  const std::string k = "\"" + key + "\":";
  const auto at = json.find(k);
  if (at == std::string::npos) {
    ADD_FAILURE() << "no key '" << key << "' in " << json;
    return NAN;
  }
  const char* p = json.c_str() + at + k.size();
  while (*p == ' ') ++p;
  if (std::string(p, 4) == "null") return NAN;
  char* end = nullptr;
  const double v = std::strtod(p, &end);
  if (end == p) ADD_FAILURE() << "key '" << key << "' holds no number";
  return v;
}

/// A strict recursive-descent check of JSON syntax (RFC 8259), enough to catch a hand-written writer's slips:
/// trailing commas, bare NaN, unquoted keys, bad escapes.
class JsonChecker {
 public:
  static bool valid(const std::string& text) {
    JsonChecker c(text);
    c.ws();
    if (!c.value()) return false;
    c.ws();
    return c.i_ == c.s_.size();
  }

 private:
  explicit JsonChecker(const std::string& s) : s_(s) {}
  bool value() {
    if (i_ >= s_.size()) return false;
    const char ch = s_[i_];
    if (ch == '{') return object();
    if (ch == '[') return array();
    if (ch == '"') return string();
    if (literal("true") || literal("false") || literal("null")) return true;
    return number();
  }
  bool object() {
    ++i_;
    ws();
    if (peek('}')) return ++i_, true;
    for (;;) {
      ws();
      if (!string()) return false;
      ws();
      if (!peek(':')) return false;
      ++i_;
      ws();
      if (!value()) return false;
      ws();
      if (peek('}')) return ++i_, true;
      if (!peek(',')) return false;
      ++i_;
    }
  }
  bool array() {
    ++i_;
    ws();
    if (peek(']')) return ++i_, true;
    for (;;) {
      ws();
      if (!value()) return false;
      ws();
      if (peek(']')) return ++i_, true;
      if (!peek(',')) return false;
      ++i_;
    }
  }
  bool string() {
    if (!peek('"')) return false;
    for (++i_; i_ < s_.size(); ++i_) {
      const unsigned char ch = static_cast<unsigned char>(s_[i_]);
      if (ch == '"') return ++i_, true;
      if (ch < 0x20) return false;
      if (ch == '\\') {
        if (++i_ >= s_.size()) return false;
        const char e = s_[i_];
        if (e == 'u') {
          for (int k = 0; k < 4; ++k)
            if (++i_ >= s_.size() || !std::isxdigit(static_cast<unsigned char>(s_[i_]))) return false;
        } else if (std::string("\"\\/bfnrt").find(e) == std::string::npos) {
          return false;
        }
      }
    }
    return false;
  }
  bool number() {
    const std::size_t start = i_;
    if (peek('-')) ++i_;
    if (peek('0')) {
      ++i_;
    } else if (!digits()) {
      return false;
    }
    if (peek('.')) {
      ++i_;
      if (!digits()) return false;
    }
    if (peek('e') || peek('E')) {
      ++i_;
      if (peek('+') || peek('-')) ++i_;
      if (!digits()) return false;
    }
    return i_ > start;
  }
  bool digits() {
    const std::size_t start = i_;
    while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
    return i_ > start;
  }
  bool literal(const char* lit) {
    const std::string l(lit);
    if (s_.compare(i_, l.size(), l) != 0) return false;
    i_ += l.size();
    return true;
  }
  bool peek(char ch) const { return i_ < s_.size() && s_[i_] == ch; }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t')) ++i_;
  }

  const std::string& s_;
  std::size_t i_ = 0;
};

}  // namespace lava_test
