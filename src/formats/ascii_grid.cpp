#include "lava_forecast/formats/ascii_grid.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "lava_forecast/core/types.hpp"

namespace lava {
namespace {

namespace fs = std::filesystem;

constexpr double kNoDataOut = -9999.0;

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw InputError("ASCII grid '" + path + "': " + problem);
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// Whitespace-separated tokens of a whole file, with line numbers for messages. Lines do not matter to the
/// format (values may wrap), only to the person reading the error.
class Tokens {
 public:
  explicit Tokens(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  bool next(std::string_view& tok) {
    while (p_ < end_ && std::isspace(static_cast<unsigned char>(*p_))) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
    if (p_ == end_) return false;
    const char* start = p_;
    while (p_ < end_ && !std::isspace(static_cast<unsigned char>(*p_))) ++p_;
    tok = std::string_view(start, static_cast<std::size_t>(p_ - start));
    return true;
  }
  /// The next token without consuming it.
  bool peek(std::string_view& tok) {
    const char* p = p_;
    std::size_t line = line_;
    bool ok = next(tok);
    p_ = p;
    line_ = line;
    return ok;
  }
  std::size_t line() const { return line_; }
  std::size_t bytesLeft() const { return static_cast<std::size_t>(end_ - p_); }

 private:
  const char* p_;
  const char* end_;
  std::size_t line_ = 1;
};

/// Locale-independent (std::strtod would honour a ROS node's locale) and exact.
bool parseNumber(std::string_view tok, double& v) {
  if (tok.size() > 1 && tok[0] == '+') tok.remove_prefix(1);  // from_chars rejects a leading '+'
  auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

bool isHeaderKey(const std::string& k) {
  static const char* const keys[] = {"ncols",     "nrows",    "xllcorner", "xllcenter", "yllcorner",
                                     "yllcenter", "cellsize", "dx",        "dy",        "nodata_value"};
  for (const char* key : keys)
    if (k == key) return true;
  return false;
}

std::string readFile(const std::string& path, const char* what) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(std::string(what) + " not found: " + path);
  if (!fs::is_regular_file(path, ec)) throw InputError(std::string(what) + " '" + path + "' is not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(std::string("cannot open ") + what + " '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(std::string("cannot read ") + what + " '" + path + "'");
  return ss.str();
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

/// The CRS of an .asc lives beside it; either case of the extension is common on data from Windows tools.
std::string readSiblingPrj(const std::string& path) {
  for (const char* ext : {".prj", ".PRJ"}) {
    fs::path prj = fs::path(path).replace_extension(ext);
    std::error_code ec;
    if (fs::is_regular_file(prj, ec)) return trim(readFile(prj.string(), "projection file"));
  }
  return {};
}

template <class T>
void appendNumber(std::string& out, T v) {
  char buf[64];
  // Shortest text that parses back to the same value.
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

template <class T>
void writeGrid(const std::string& path, const Grid<T>& g) {
  const RasterGeometry& geo = g.geo;
  if (geo.cols <= 0 || geo.rows <= 0 || g.data.size() != geo.size())
    throw InputError("cannot write ASCII grid '" + path + "': the grid is empty or its data does not match its size");
  if (!(geo.dx > 0) || !(geo.dy > 0))
    throw InputError("cannot write ASCII grid '" + path + "': the cell size must be positive");

  std::string head;
  head += "ncols ";
  appendNumber(head, geo.cols);
  head += "\nnrows ";
  appendNumber(head, geo.rows);
  head += "\nxllcorner ";
  appendNumber(head, geo.x_min);
  head += "\nyllcorner ";
  appendNumber(head, geo.yMin());
  if (geo.dx == geo.dy) {
    head += "\ncellsize ";
    appendNumber(head, geo.dx);
  } else {  // GDAL's extension for non-square cells
    head += "\ndx ";
    appendNumber(head, geo.dx);
    head += "\ndy ";
    appendNumber(head, geo.dy);
  }
  head += "\nNODATA_value ";
  appendNumber(head, kNoDataOut);
  head += '\n';

  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw InputError("cannot write ASCII grid '" + path + "': " + std::strerror(errno));
  bool ok = std::fwrite(head.data(), 1, head.size(), f) == head.size();
  std::string row;
  for (int r = 0; r < geo.rows && ok; ++r) {
    row.clear();
    for (int c = 0; c < geo.cols; ++c) {
      if (c) row += ' ';
      T v = g.at(c, r);
      if (std::isfinite(v))
        appendNumber(row, v);
      else
        appendNumber(row, kNoDataOut);
    }
    row += '\n';
    ok = std::fwrite(row.data(), 1, row.size(), f) == row.size();
  }
  int err = ok ? 0 : errno;
  if (std::fclose(f) != 0 && ok) {
    ok = false;
    err = errno;
  }
  if (!ok) throw InputError("cannot write ASCII grid '" + path + "': " + std::strerror(err));

  if (!geo.crs.empty()) {
    std::string prj = fs::path(path).replace_extension(".prj").string();
    std::ofstream out(prj, std::ios::binary);
    out << geo.crs;
    out.close();
    if (!out) throw InputError("cannot write projection file '" + prj + "'");
  }
}

}  // namespace

Grid<double> readAsciiGrid(const std::string& path) {
  const std::string text = readFile(path, "ASCII grid file");
  Tokens toks(text);

  // Header: key/value pairs until the first token that is no known key.
  double ncols = NAN, nrows = NAN, xll = NAN, yll = NAN, cellsize = NAN, dx = NAN, dy = NAN;
  bool x_centre = false, y_centre = false, has_nodata = false;
  double nodata = 0.0;
  std::string_view tok;
  while (toks.peek(tok)) {
    const std::string key = lower(tok);
    double dummy;
    if (!isHeaderKey(key)) {
      if (parseNumber(tok, dummy)) break;  // first value
      fail(path, "bad header: unknown key '" + std::string(tok) + "' on line " + std::to_string(toks.line()));
    }
    toks.next(tok);
    std::string_view val;
    double v;
    if (!toks.next(val) || !parseNumber(val, v))
      fail(path, "bad header: '" + key + "' needs a numeric value on line " + std::to_string(toks.line()));
    double* slot = nullptr;
    if (key == "ncols") slot = &ncols;
    else if (key == "nrows") slot = &nrows;
    else if (key == "xllcorner" || key == "xllcenter") {
      if (!std::isnan(xll)) fail(path, "bad header: both xllcorner and xllcenter, or one twice");
      slot = &xll;
      x_centre = key == "xllcenter";
    } else if (key == "yllcorner" || key == "yllcenter") {
      if (!std::isnan(yll)) fail(path, "bad header: both yllcorner and yllcenter, or one twice");
      slot = &yll;
      y_centre = key == "yllcenter";
    } else if (key == "cellsize") slot = &cellsize;
    else if (key == "dx") slot = &dx;
    else if (key == "dy") slot = &dy;
    else {  // nodata_value
      if (has_nodata) fail(path, "bad header: duplicate key 'nodata_value'");
      has_nodata = true;
      nodata = v;
      continue;
    }
    if (!std::isnan(*slot)) fail(path, "bad header: duplicate key '" + key + "'");
    if (!std::isfinite(v)) fail(path, "bad header: '" + key + "' is not finite");
    *slot = v;
  }

  const std::pair<const char*, double> counts[] = {{"ncols", ncols}, {"nrows", nrows}};
  for (const auto& [name, v] : counts) {
    if (std::isnan(v)) fail(path, std::string("bad header: missing '") + name + "'");
    if (v < 1 || v > std::numeric_limits<int>::max() || v != std::floor(v))
      fail(path, std::string("bad header: '") + name + "' must be a positive integer");
  }
  if (std::isnan(xll)) fail(path, "bad header: missing 'xllcorner' or 'xllcenter'");
  if (std::isnan(yll)) fail(path, "bad header: missing 'yllcorner' or 'yllcenter'");
  if (!std::isnan(cellsize)) {
    if (!std::isnan(dx) || !std::isnan(dy)) fail(path, "bad header: 'cellsize' together with 'dx'/'dy'");
    dx = dy = cellsize;
  } else if (std::isnan(dx) || std::isnan(dy)) {
    fail(path, "bad header: missing 'cellsize'");
  }
  if (!(dx > 0) || !(dy > 0)) fail(path, "bad header: the cell size must be positive");

  RasterGeometry geo;
  geo.cols = static_cast<int>(ncols);
  geo.rows = static_cast<int>(nrows);
  geo.dx = dx;
  geo.dy = dy;
  geo.x_min = x_centre ? xll - 0.5 * dx : xll;
  const double y_min = y_centre ? yll - 0.5 * dy : yll;
  geo.y_max = y_min + geo.rows * dy;

  const std::size_t n = geo.size();
  const std::string expected = std::to_string(n) + " (" + std::to_string(geo.cols) + " x " +
                               std::to_string(geo.rows) + ")";
  // Every value takes at least two bytes but the last; checked before allocating for a corrupt header.
  if (n > toks.bytesLeft() / 2 + 1) fail(path, "too few values: expected " + expected + ", the file is too short");

  Grid<double> g(geo, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    if (!toks.next(tok))
      fail(path, "too few values: expected " + expected + ", found " + std::to_string(i));
    double v;
    if (!parseNumber(tok, v))
      fail(path, "non-numeric value '" + std::string(tok.substr(0, 40)) + "' at row " + std::to_string(i / geo.cols) +
                     ", column " + std::to_string(i % geo.cols) + " (line " + std::to_string(toks.line()) + ")");
    g.data[i] = (has_nodata && v == nodata) || !std::isfinite(v) ? nan : v;
  }
  if (toks.next(tok)) {
    std::size_t extra = 1;
    while (toks.next(tok)) ++extra;
    fail(path, "too many values: expected " + expected + ", found " + std::to_string(n + extra));
  }

  g.geo.crs = readSiblingPrj(path);
  return g;
}

void writeAsciiGrid(const std::string& path, const Grid<float>& g) { writeGrid(path, g); }
void writeAsciiGrid(const std::string& path, const Grid<double>& g) { writeGrid(path, g); }

}  // namespace lava
