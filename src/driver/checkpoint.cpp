#include "lava_forecast/driver/checkpoint.hpp"

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string_view>
#include <type_traits>

#include "lava_forecast/core/scene.hpp"

namespace lava {

namespace {

constexpr char kMagic[] = "lava_forecast nowcast checkpoint\n";
constexpr std::uint32_t kVersion = 1;

std::uint64_t fnv1a(std::string_view s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

/// Little-endian encoding of the payload (the build hosts are little-endian; the byte order is fixed anyway).
class Writer {
 public:
  template <class T>
  void raw(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    out_.append(b, sizeof(T));
  }
  void f64(double v) { raw(v); }
  void u64(std::uint64_t v) { raw(v); }
  void str(const std::string& s) {
    u64(s.size());
    out_ += s;
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    u64(v.size());
    for (T x : v) raw(x);
  }
  template <class T>
  void grid(const Grid<T>& g) {
    raw<std::int32_t>(g.geo.cols);
    raw<std::int32_t>(g.geo.rows);
    f64(g.geo.x_min);
    f64(g.geo.y_max);
    f64(g.geo.dx);
    f64(g.geo.dy);
    str(g.geo.crs);
    vec(g.data);
  }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

class Reader {
 public:
  /// Reads `s` in place: the bytes must outlive the Reader, so a temporary string is refused.
  explicit Reader(std::string_view s) : p_(s.data()), end_(s.data() + s.size()) {}
  explicit Reader(std::string&&) = delete;
  template <class T>
  T raw() {
    if (static_cast<std::size_t>(end_ - p_) < sizeof(T)) throw InputError("checkpoint: its payload is truncated");
    T v;
    std::memcpy(&v, p_, sizeof(T));
    p_ += sizeof(T);
    return v;
  }
  double f64() { return raw<double>(); }
  std::uint64_t u64() { return raw<std::uint64_t>(); }
  std::size_t count(std::size_t item) {
    const std::uint64_t n = u64();
    if (n > static_cast<std::uint64_t>(end_ - p_) / item) throw InputError("checkpoint: its payload is truncated");
    return static_cast<std::size_t>(n);
  }
  std::string str() {
    const std::size_t n = count(1);
    std::string s(p_, n);
    p_ += n;
    return s;
  }
  template <class T>
  std::vector<T> vec() {
    std::vector<T> v(count(sizeof(T)));
    for (T& x : v) x = raw<T>();
    return v;
  }
  template <class T>
  Grid<T> grid() {
    Grid<T> g;
    g.geo.cols = raw<std::int32_t>();
    g.geo.rows = raw<std::int32_t>();
    g.geo.x_min = f64();
    g.geo.y_max = f64();
    g.geo.dx = f64();
    g.geo.dy = f64();
    g.geo.crs = str();
    g.data = vec<T>();
    if (g.geo.cols < 0 || g.geo.rows < 0 || (!g.data.empty() && g.data.size() != g.geo.size()))
      throw InputError("checkpoint: a grid's cells do not match its size");
    return g;
  }
  bool done() const { return p_ == end_; }

 private:
  const char* p_;
  const char* end_;
};

void writeVent(Writer& w, const VentObservation& o) {
  w.f64(o.time);
  w.raw<std::uint8_t>(o.active ? 1 : 0);
  const Vent& v = o.vent;
  w.str(v.id);
  w.f64(v.position.x);
  w.f64(v.position.y);
  w.f64(v.rate.start);
  w.f64(v.rate.end);
  w.u64(v.rate.points.size());
  for (const auto& [t, q] : v.rate.points) {
    w.f64(t);
    w.f64(q);
  }
  w.f64(v.temperature);
  w.f64(v.rate_stddev);
  w.f64(v.lonlat.x);
  w.f64(v.lonlat.y);
}

VentObservation readVent(Reader& r) {
  VentObservation o;
  o.time = r.f64();
  o.active = r.raw<std::uint8_t>() != 0;
  Vent& v = o.vent;
  v.id = r.str();
  v.position.x = r.f64();
  v.position.y = r.f64();
  v.rate.start = r.f64();
  v.rate.end = r.f64();
  const std::size_t n = r.count(2 * sizeof(double));
  for (std::size_t k = 0; k < n; ++k) {
    const double t = r.f64();
    v.rate.points.push_back({t, r.f64()});
  }
  v.temperature = r.f64();
  v.rate_stddev = r.f64();
  v.lonlat.x = r.f64();
  v.lonlat.y = r.f64();
  return o;
}

void writeParticles(Writer& w, const ParticleSet& p) {
  w.vec(p.x);
  w.vec(p.y);
  w.vec(p.volume);
  w.vec(p.h);
  w.vec(p.ux);
  w.vec(p.uy);
  w.vec(p.support);
  w.vec(p.T);
}

ParticleSet readParticles(Reader& r) {
  ParticleSet p;
  p.x = r.vec<double>();
  p.y = r.vec<double>();
  p.volume = r.vec<double>();
  p.h = r.vec<double>();
  p.ux = r.vec<double>();
  p.uy = r.vec<double>();
  p.support = r.vec<double>();
  p.T = r.vec<double>();
  return p;
}

}  // namespace

void writeCheckpoint(const std::string& path, const NowcastSnapshot& s) {
  Writer w;
  w.f64(s.epoch);
  w.u64(s.vents.size());
  for (const VentObservation& v : s.vents) writeVent(w, v);
  w.grid(s.terrain);
  w.raw<std::uint8_t>((s.periodic_x ? 1 : 0) | (s.periodic_y ? 2 : 0));
  w.raw<std::uint8_t>(s.built ? 1 : 0);
  w.f64(s.spacing);
  const DriverState& d = s.driver;
  writeParticles(w, d.particles);
  for (double v : {d.time, d.outflow, d.solidified, d.erupted, d.start_time, d.next_sample, d.dt_min, d.dt_max})
    w.f64(v);
  w.vec(d.pending);
  w.grid(d.deposit);
  w.u64(d.samples);
  w.u64(d.steps);
  w.grid(d.max_thickness);
  w.grid(d.arrival_time);
  w.grid(d.last_sample);
  w.raw(d.last_sample_since);

  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    Writer head;
    head.raw(kVersion);
    head.u64(w.bytes().size());
    f.write(kMagic, sizeof kMagic - 1);
    f << head.bytes() << w.bytes();
    Writer tail;
    tail.u64(fnv1a(w.bytes()));
    f << tail.bytes();
    if (!f.flush()) throw InputError("checkpoint: cannot write '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError("checkpoint: cannot replace '" + path + "' by '" + tmp + "'");
  }
}

NowcastSnapshot readCheckpoint(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError("checkpoint: cannot open '" + path + "'");
  const std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::size_t m = sizeof kMagic - 1;
  if (all.compare(0, m, kMagic) != 0) throw InputError("checkpoint: '" + path + "' is not a lava_forecast checkpoint");
  const std::string_view bytes(all);
  Reader head(bytes.substr(m, sizeof(std::uint32_t) + sizeof(std::uint64_t)));
  const auto version = head.raw<std::uint32_t>();
  if (version != kVersion)
    throw InputError("checkpoint: '" + path + "' has format version " + std::to_string(version) + ", this build reads " +
                     std::to_string(kVersion));
  const std::uint64_t size = head.u64();
  const std::size_t start = m + sizeof(std::uint32_t) + sizeof(std::uint64_t);
  if (all.size() != start + size + sizeof(std::uint64_t))
    throw InputError("checkpoint: '" + path + "' is truncated or has trailing bytes");
  const std::string_view payload = bytes.substr(start, size);
  Reader tail(bytes.substr(start + size));
  if (tail.u64() != fnv1a(payload)) throw InputError("checkpoint: '" + path + "' is corrupt (its checksum does not match)");

  return decodeCheckpointPayload(payload, "'" + path + "'");
}

NowcastSnapshot decodeCheckpointPayload(std::string_view payload, const std::string& name) {
  Reader r(payload);
  NowcastSnapshot s;
  s.epoch = r.f64();
  const std::size_t nv = r.count(1);
  for (std::size_t k = 0; k < nv; ++k) s.vents.push_back(readVent(r));
  s.terrain = r.grid<double>();
  const auto per = r.raw<std::uint8_t>();
  s.periodic_x = per & 1;
  s.periodic_y = per & 2;
  s.built = r.raw<std::uint8_t>() != 0;
  s.spacing = r.f64();
  DriverState& d = s.driver;
  d.particles = readParticles(r);
  for (double* v : {&d.time, &d.outflow, &d.solidified, &d.erupted, &d.start_time, &d.next_sample, &d.dt_min, &d.dt_max})
    *v = r.f64();
  d.pending = r.vec<double>();
  d.deposit = r.grid<double>();
  d.samples = r.u64();
  d.steps = r.u64();
  d.max_thickness = r.grid<float>();
  d.arrival_time = r.grid<float>();
  d.last_sample = r.grid<float>();
  d.last_sample_since = r.raw<float>();
  if (!r.done()) throw InputError("checkpoint: " + name + " has bytes past its state");
  return s;
}

}  // namespace lava
