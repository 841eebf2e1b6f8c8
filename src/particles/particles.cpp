// Particle storage, ownership by the finest containing patch, migration and the leapfrog pieces
// (see particles.hpp for the contracts).
#include "strata/particles/particles.hpp"


#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace strata {

// ---- positions and cells -------------------------------------------------------------------

// The out-of-line part of wrap_periodic, for a position outside the domain in some dimension.
std::array<double, 3> wrap_periodic_slow(const Geometry& geometry, std::array<double, 3> x) {
  for (int d = 0; d < 3; ++d) {
    const auto s = static_cast<std::size_t>(d);
    if (!geometry.active(d) || !geometry.periodic(d)) continue;
    const double lo = geometry.lo[s], hi = geometry.hi[s];
    if (x[s] >= lo && x[s] < hi) continue;
    const double length = hi - lo;
    double y = x[s] - lo;
    y -= length * std::floor(y / length);
    x[s] = lo + y;
    // Round-off can land a position just below lo on hi itself (y rounds to length): that is the
    // same point as lo.
    if (!(x[s] < hi) || x[s] < lo) x[s] = lo;
  }
  return x;
}

// ---- patch look-up ---------------------------------------------------------------------------

PatchLocator::PatchLocator(const Level& level) : PatchLocator(level.boxes(), level.domain()) {}

PatchLocator::PatchLocator(std::vector<Box> boxes, const Box& domain) : boxes_(std::move(boxes)), domain_(domain) {
  // Bins about as wide as the narrowest patch, so a bin meets few patches; at most ~2^18 bins.
  for (int d = 0; d < 3; ++d) {
    Index narrowest = domain_.length(d);
    for (const Box& b : boxes_) {
      const Box in = intersect(b, domain_);
      if (!in.empty()) narrowest = std::min(narrowest, in.length(d));
    }
    width_[d] = std::max<Index>(1, narrowest);
  }
  auto count_bins = [&] {
    for (int d = 0; d < 3; ++d) bins_[d] = (domain_.length(d) + width_[d] - 1) / width_[d];
    return bins_[0] * bins_[1] * bins_[2];
  };
  while (count_bins() > (Index(1) << 18))
    for (int d = 0; d < 3; ++d)
      if (bins_[d] > 1) width_[d] *= 2;

  // Boxes are binned by their part inside the domain; bins list them in increasing number, so
  // the first match of a look-up is the lowest-numbered box.
  auto bin_range = [&](const Box& b, int d) {
    return std::pair<Index, Index>{(b.lo[d] - domain_.lo[d]) / width_[d], (b.hi[d] - domain_.lo[d]) / width_[d]};
  };
  const std::size_t nbins = static_cast<std::size_t>(bins_[0] * bins_[1] * bins_[2]);
  std::vector<std::int32_t> count(nbins + 1, 0);
  auto for_bins = [&](const Box& whole, auto&& f) {
    const Box b = intersect(whole, domain_);
    if (b.empty()) return;
    const auto [x0, x1] = bin_range(b, 0);
    const auto [y0, y1] = bin_range(b, 1);
    const auto [z0, z1] = bin_range(b, 2);
    for (Index k = z0; k <= z1; ++k)
      for (Index j = y0; j <= y1; ++j)
        for (Index i = x0; i <= x1; ++i) f(static_cast<std::size_t>(i + bins_[0] * (j + bins_[1] * k)));
  };
  for (const Box& b : boxes_) for_bins(b, [&](std::size_t bin) { ++count[bin + 1]; });
  start_.assign(nbins + 1, 0);
  std::partial_sum(count.begin(), count.end(), start_.begin());
  list_.assign(static_cast<std::size_t>(start_.back()), 0);
  std::vector<std::int32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t p = 0; p < boxes_.size(); ++p)
    for_bins(boxes_[p], [&](std::size_t bin) { list_[static_cast<std::size_t>(fill[bin]++)] = std::int32_t(p); });
}

int PatchLocator::find(const IntVect& cell) const {
  if (!domain_.contains(cell)) return -1;
  const Index i = (cell[0] - domain_.lo[0]) / width_[0];
  const Index j = (cell[1] - domain_.lo[1]) / width_[1];
  const Index k = (cell[2] - domain_.lo[2]) / width_[2];
  const auto bin = static_cast<std::size_t>(i + bins_[0] * (j + bins_[1] * k));
  for (std::int32_t at = start_[bin]; at < start_[bin + 1]; ++at) {
    const std::int32_t p = list_[static_cast<std::size_t>(at)];
    if (boxes_[static_cast<std::size_t>(p)].contains(cell)) return p;
  }
  return -1;
}

const PatchLocator& PatchLocatorCache::get(const Level& level) {
  const auto l = static_cast<std::size_t>(level.index());
  if (locators_.size() <= l) locators_.resize(l + 1);
  std::optional<PatchLocator>& cached = locators_[l];
  if (!cached || !cached->built_for(level.boxes(), level.domain())) cached.emplace(level);
  return *cached;
}

// ---- storage ----------------------------------------------------------------------------------

void Particles::reserve(std::size_t n) {
  id_.reserve(n);
  mass_.reserve(n);
  for (int d = 0; d < 3; ++d) {
    x_[static_cast<std::size_t>(d)].reserve(n);
    v_[static_cast<std::size_t>(d)].reserve(n);
  }
  for (auto& a : attr_) a.reserve(n);
  level_.reserve(n);
  patch_.reserve(n);
}

void Particles::resize(std::size_t n) {
  id_.resize(n);
  mass_.resize(n);
  for (int d = 0; d < 3; ++d) {
    x_[static_cast<std::size_t>(d)].resize(n);
    v_[static_cast<std::size_t>(d)].resize(n);
  }
  for (auto& a : attr_) a.resize(n, 0.0);
  level_.resize(n, -1);
  patch_.resize(n, -1);
}

void Particles::clear() { resize(0); }

std::size_t Particles::add(std::int64_t id, double mass, const std::array<double, 3>& x,
                           const std::array<double, 3>& v) {
  id_.push_back(id);
  mass_.push_back(mass);
  for (std::size_t d = 0; d < 3; ++d) {
    x_[d].push_back(x[d]);
    v_[d].push_back(v[d]);
  }
  for (auto& a : attr_) a.push_back(0.0);
  level_.push_back(-1);
  patch_.push_back(-1);
  return id_.size() - 1;
}

int Particles::add_attribute(const std::string& name) {
  if (attribute_index(name) >= 0) throw std::invalid_argument("Particles: attribute \"" + name + "\" exists");
  attr_names_.push_back(name);
  attr_.emplace_back(size(), 0.0);
  return num_attributes() - 1;
}

int Particles::attribute_index(const std::string& name) const {
  for (std::size_t a = 0; a < attr_names_.size(); ++a)
    if (attr_names_[a] == name) return static_cast<int>(a);
  return -1;
}

std::span<double> Particles::attribute(const std::string& name) {
  const int a = attribute_index(name);
  if (a < 0) throw std::out_of_range("Particles: no attribute \"" + name + "\"");
  return attribute(a);
}
std::span<const double> Particles::attribute(const std::string& name) const {
  const int a = attribute_index(name);
  if (a < 0) throw std::out_of_range("Particles: no attribute \"" + name + "\"");
  return attribute(a);
}

void Particles::swap_attribute(int a, std::vector<double>& values) {
  if (a < 0 || a >= num_attributes()) throw std::out_of_range("Particles::swap_attribute: no such attribute");
  if (values.size() != size()) throw std::invalid_argument("Particles::swap_attribute: one value per particle needed");
  attr_[static_cast<std::size_t>(a)].swap(values);
}

void Particles::permute(const std::vector<std::size_t>& order) {
  auto gather = [&](auto& v) {
    std::remove_reference_t<decltype(v)> out(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) out[k] = v[order[k]];
    v.swap(out);
  };
  gather(id_);
  gather(mass_);
  for (std::size_t d = 0; d < 3; ++d) {
    gather(x_[d]);
    gather(v_[d]);
  }
  for (auto& a : attr_) gather(a);
  gather(level_);
  gather(patch_);
}

// ---- migration -------------------------------------------------------------------------------

namespace {
// Doubles per particle in a migration message: id (bit pattern), mass, x[3], v[3], level, patch,
// then the attributes.
constexpr int kFixedWords = 10;

double bits_to_double(std::int64_t v) {
  double d;
  std::memcpy(&d, &v, sizeof d);
  return d;
}
std::int64_t double_to_bits(double d) {
  std::int64_t v;
  std::memcpy(&v, &d, sizeof v);
  return v;
}
}  // namespace

MigrationStats Particles::assign_to_hierarchy(const Hierarchy& hierarchy, int min_level, Search search) {
  const Geometry& g = hierarchy.geometry();
  const Comm& comm = hierarchy.comm();
  const int me = comm.rank(), nranks = comm.size();
  MigrationStats stats;

  // The levels (fetched once: Hierarchy::level checks its argument, and the loop below asks for
  // a level several times per particle) and their look-ups, rebuilt only for levels whose boxes
  // changed since the last call.
  locators_.truncate(hierarchy.num_levels());
  std::vector<const Level*> levels;
  std::vector<const PatchLocator*> locators;
  std::vector<CellMap> maps;
  levels.reserve(static_cast<std::size_t>(hierarchy.num_levels()));
  locators.reserve(static_cast<std::size_t>(hierarchy.num_levels()));
  maps.reserve(static_cast<std::size_t>(hierarchy.num_levels()));
  for (int l = 0; l < hierarchy.num_levels(); ++l) {
    levels.push_back(&hierarchy.level(l));
    locators.push_back(&locators_.get(hierarchy.level(l)));
    maps.emplace_back(hierarchy.level(l));
  }
  auto level_at = [&](int l) -> const Level& { return *levels[static_cast<std::size_t>(l)]; };

  // 1-2: boundaries and the owner of every local particle (−1: removed).
  const std::size_t n = size();
  std::vector<int> dest(n, -1);
  const int finest = hierarchy.num_levels() - 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (level_[i] >= 0 && level_[i] < min_level && patch_[i] >= 0) {  // kept by its (unchanged) coarser level
      if (level_[i] > finest || patch_[i] >= level_at(level_[i]).num_patches())
        throw std::logic_error("Particles: a kept particle's patch no longer exists");
      dest[i] = level_at(level_[i]).owner()[static_cast<std::size_t>(patch_[i])];
      continue;
    }
    std::array<double, 3> x = position_of(i);
    bool keep = true;
    for (int d = 0; d < 3; ++d) {
      const auto s = static_cast<std::size_t>(d);
      if (!std::isfinite(x[s]))
        throw std::runtime_error("Particles: particle " + std::to_string(id_[i]) + " has a non-finite position");
      if (!g.active(d) || g.periodic(d)) continue;
      if (x[s] >= g.lo[s] && x[s] < g.hi[s]) continue;
      const int side = x[s] < g.lo[s] ? 0 : 1;
      if (g.boundary[s][static_cast<std::size_t>(side)] != Boundary::Reflecting) {
        keep = false;
        break;
      }
      // Mirror image in the wall; a position exactly on the high wall moves just inside. One
      // that is still outside moved more than a domain length in one step: removed.
      double mirrored = side == 0 ? 2.0 * g.lo[s] - x[s] : 2.0 * g.hi[s] - x[s];
      if (mirrored == g.hi[s]) mirrored = std::nextafter(g.hi[s], g.lo[s]);
      if (mirrored < g.lo[s] || mirrored >= g.hi[s]) {
        keep = false;
        break;
      }
      x[s] = mirrored;
      v_[s][i] = -v_[s][i];
    }
    if (!keep) {
      ++stats.removed;
      continue;
    }
    x = wrap_periodic(g, x);
    for (std::size_t d = 0; d < 3; ++d) x_[d][i] = x[d];
    const int top = search == Search::NoFiner && level_[i] >= 0 ? std::min(level_[i], finest) : finest;
    // Still in its patch of the level the search starts from: that patch (a level's boxes are
    // disjoint, so the search would find it), without the look-up.
    if (level_[i] == top && patch_[i] >= 0 && patch_[i] < level_at(top).num_patches() &&
        level_at(top).box(patch_[i]).contains(maps[static_cast<std::size_t>(top)].cell(x))) {
      dest[i] = level_at(top).owner()[static_cast<std::size_t>(patch_[i])];
      continue;
    }
    level_[i] = patch_[i] = -1;
    for (int l = top; l >= 0; --l) {
      const int p = locators[static_cast<std::size_t>(l)]->find(maps[static_cast<std::size_t>(l)].cell(x));
      if (p < 0) continue;
      level_[i] = l;
      patch_[i] = p;
      dest[i] = level_at(l).owner()[static_cast<std::size_t>(p)];
      break;
    }
    if (dest[i] < 0) throw std::logic_error("Particles: a particle lies in no patch of the root level");
  }

  // 3: the leaving particles, packed per destination rank in storage order, in one sparse
  // all-to-all (Comm::exchange_blocks: a message only to a rank that receives particles).
  const int words = kFixedWords + num_attributes();
  std::vector<int> send_count(static_cast<std::size_t>(nranks), 0);
  for (std::size_t i = 0; i < n; ++i)
    if (dest[i] >= 0 && dest[i] != me) send_count[static_cast<std::size_t>(dest[i])] += words;
  std::vector<int> send_offset(static_cast<std::size_t>(nranks) + 1, 0);
  std::partial_sum(send_count.begin(), send_count.end(), send_offset.begin() + 1);
  std::vector<double> send(static_cast<std::size_t>(send_offset.back()));
  {
    std::vector<int> at(send_offset.begin(), send_offset.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (dest[i] < 0 || dest[i] == me) continue;
      double* w = send.data() + at[static_cast<std::size_t>(dest[i])];
      at[static_cast<std::size_t>(dest[i])] += words;
      w[0] = bits_to_double(id_[i]);
      w[1] = mass_[i];
      for (std::size_t d = 0; d < 3; ++d) {
        w[2 + d] = x_[d][i];
        w[5 + d] = v_[d][i];
      }
      w[8] = double(level_[i]);
      w[9] = double(patch_[i]);
      for (std::size_t a = 0; a < attr_.size(); ++a) w[kFixedWords + a] = attr_[a][i];
      ++stats.sent;
    }
  }
  const std::vector<double> recv = comm.exchange_blocks(send, send_count);

  // The particles staying here, then the arrivals (in rank order), then one sort by id.
  // Usually every particle stays: the arrays are then already in place (an identity permute would
  // copy each of them).
  if (std::count(dest.begin(), dest.end(), me) != static_cast<std::ptrdiff_t>(n)) {
    std::vector<std::size_t> stay;
    stay.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
      if (dest[i] == me) stay.push_back(i);
    permute(stay);
  }
  const std::size_t kept = size();
  const std::size_t arrived = recv.size() / static_cast<std::size_t>(words);
  stats.received = static_cast<std::int64_t>(arrived);
  resize(kept + arrived);
  for (std::size_t r = 0; r < arrived; ++r) {
    const double* w = recv.data() + r * static_cast<std::size_t>(words);
    const std::size_t i = kept + r;
    id_[i] = double_to_bits(w[0]);
    mass_[i] = w[1];
    for (std::size_t d = 0; d < 3; ++d) {
      x_[d][i] = w[2 + d];
      v_[d][i] = w[5 + d];
    }
    level_[i] = static_cast<int>(w[8]);
    patch_[i] = static_cast<int>(w[9]);
    for (std::size_t a = 0; a < attr_.size(); ++a) attr_[a][i] = w[kFixedWords + a];
  }
  // Usually nothing moved rank and the order already holds (arrivals come after every local id).
  bool ordered = true;
  for (std::size_t i = 1; i < size() && ordered; ++i) ordered = id_[i - 1] < id_[i];
  if (ordered) return stats;
  std::vector<std::size_t> order(size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(id_[a], x_[0][a], x_[1][a], x_[2][a]) < std::tie(id_[b], x_[0][b], x_[1][b], x_[2][b]);
  });
  if (!std::is_sorted(order.begin(), order.end())) permute(order);
  return stats;
}

// ---- leapfrog pieces -------------------------------------------------------------------------

void Particles::kick(double dt, const std::array<std::vector<double>, 3>& g, double a, double adot, int level) {
  if (!(a > 0.0)) throw std::invalid_argument("Particles::kick: scale factor must be positive");
  for (const auto& gd : g)
    if (gd.size() != size()) throw std::invalid_argument("Particles::kick: one acceleration per particle needed");
  // v(t+dt) = v e^{-H dt} + (g/a) ∫_0^dt e^{-H(dt-s)} ds = v e^{-H dt} + (g/a)(1 - e^{-H dt})/H.
  double decay = 1.0, gain = dt / a;
  if (adot != 0.0) {
    const double h = adot / a;
    decay = std::exp(-h * dt);
    gain = -std::expm1(-h * dt) / h / a;
  }
  const std::size_t n = size();
  for (std::size_t d = 0; d < 3; ++d) {
    double* v = v_[d].data();
    const double* gd = g[d].data();
    if (level < 0) {
      if (adot == 0.0)
        for (std::size_t i = 0; i < n; ++i) v[i] += gd[i] * gain;
      else
        for (std::size_t i = 0; i < n; ++i) v[i] = v[i] * decay + gd[i] * gain;
    } else {
      for (std::size_t i = 0; i < n; ++i)
        if (level_[i] == level) v[i] = adot == 0.0 ? v[i] + gd[i] * gain : v[i] * decay + gd[i] * gain;
    }
  }
}

void Particles::kick_one(std::size_t i, double dt, const std::array<double, 3>& g, double a, double adot) {
  if (!(a > 0.0)) throw std::invalid_argument("Particles::kick_one: scale factor must be positive");
  double decay = 1.0, gain = dt / a;
  if (adot != 0.0) {
    const double h = adot / a;
    decay = std::exp(-h * dt);
    gain = -std::expm1(-h * dt) / h / a;
  }
  for (std::size_t d = 0; d < 3; ++d)
    v_[d][i] = adot == 0.0 ? v_[d][i] + g[d] * gain : v_[d][i] * decay + g[d] * gain;
}

void Particles::drift_one(std::size_t i, double dt, double a) {
  if (!(a > 0.0)) throw std::invalid_argument("Particles::drift_one: scale factor must be positive");
  const double step = dt / a;
  for (std::size_t d = 0; d < 3; ++d) x_[d][i] += v_[d][i] * step;
}

void Particles::drift(double dt, double a, int level) {
  if (!(a > 0.0)) throw std::invalid_argument("Particles::drift: scale factor must be positive");
  const double step = dt / a;
  const std::size_t n = size();
  for (std::size_t d = 0; d < 3; ++d) {
    double* x = x_[d].data();
    const double* v = v_[d].data();
    if (level < 0) {
      for (std::size_t i = 0; i < n; ++i) x[i] += v[i] * step;
    } else {
      for (std::size_t i = 0; i < n; ++i)
        if (level_[i] == level) x[i] += v[i] * step;
    }
  }
}

double Particles::timestep(const Level& level, double courant, double a, bool finer_too) const {
  double dt = std::numeric_limits<double>::infinity();
  for (int d = 0; d < 3; ++d) {
    if (!level.geometry().active(d)) continue;
    double vmax = 0.0;
    const auto& v = v_[static_cast<std::size_t>(d)];
    for (std::size_t i = 0; i < size(); ++i)
      if (level_[i] == level.index() || (finer_too && level_[i] > level.index())) vmax = std::max(vmax, std::fabs(v[i]));
    vmax = level.comm().max(vmax);
    if (vmax > 0.0) dt = std::min(dt, courant * a * level.dx(d) / vmax);
  }
  return dt;
}

}  // namespace strata
