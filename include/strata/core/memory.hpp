// A ledger of allocated array bytes per kind ("hydro.state", "hydro.ghosts", "gravity.potential",
// "particles", ...), kept by the sites that allocate: the run's owner hands one ledger to the
// mesh, the solvers and the particles, and each allocation claims its bytes under a kind it is
// told (the mesh files them under the labels its owner gives its fields; it knows nothing of what
// they are). Per kind the ledger keeps the bytes held now, the most ever held at once, and the
// sum of every claim (zero means: never allocated), plus the peak of the total over all kinds, what
// each kind held at that moment and the moment itself (as the owner last named it: set_moment).
#pragma once

#include <algorithm>
#include <cstddef>
#include <map>
#include <string>
#include <utility>

namespace strata {

class MemoryLedger {
 public:
  struct Kind {
    std::size_t current = 0;    // bytes held now
    std::size_t peak = 0;       // the most held at once
    std::size_t allocated = 0;  // every claim summed (0: never allocated)
    long long claims = 0;       // how many claims
    std::size_t at_peak = 0;    // bytes held when the total over all kinds peaked
  };
  // Where the run is (a static label, the cycle, the level), as the owner says; the peak of the
  // total keeps the last moment named before it.
  struct Moment {
    const char* what = "";
    long long cycle = 0;
    int level = -1;
  };

  void add(const std::string& kind, std::size_t bytes) {
    Kind& k = kinds_[kind];
    k.current += bytes;
    k.allocated += bytes;
    ++k.claims;
    k.peak = std::max(k.peak, k.current);
    current_ += bytes;
    if (current_ > peak_) {
      peak_ = current_;
      for (auto& [name, each] : kinds_) each.at_peak = each.current;
      peak_moment_ = moment_;
    }
  }
  void remove(const std::string& kind, std::size_t bytes) {
    Kind& k = kinds_[kind];
    bytes = std::min(bytes, k.current);
    k.current -= bytes;
    current_ -= bytes;
  }
  // An owner that watches a growing container reports its size: the difference is claimed
  // (counted as allocated when it grows) or given back.
  void set(const std::string& kind, std::size_t bytes) {
    const std::size_t now = current(kind);
    if (bytes > now) add(kind, bytes - now);
    else remove(kind, now - bytes);
  }

  void set_moment(const char* what, long long cycle, int level) { moment_ = {what, cycle, level}; }
  const Moment& peak_moment() const { return peak_moment_; }

  const std::map<std::string, Kind>& kinds() const { return kinds_; }
  std::size_t current() const { return current_; }
  std::size_t peak() const { return peak_; }
  std::size_t current(const std::string& kind) const {
    auto it = kinds_.find(kind);
    return it == kinds_.end() ? 0 : it->second.current;
  }
  std::size_t allocated(const std::string& kind) const {
    auto it = kinds_.find(kind);
    return it == kinds_.end() ? 0 : it->second.allocated;
  }
  std::size_t peak(const std::string& kind) const {
    auto it = kinds_.find(kind);
    return it == kinds_.end() ? 0 : it->second.peak;
  }
  // Bytes of `kind` held when the total over all kinds peaked (these sum to peak()).
  std::size_t at_peak(const std::string& kind) const {
    auto it = kinds_.find(kind);
    return it == kinds_.end() ? 0 : it->second.at_peak;
  }

 private:
  std::map<std::string, Kind> kinds_;
  std::size_t current_ = 0, peak_ = 0;
  Moment moment_, peak_moment_;
};

// The bytes one owner holds in a ledger, given back when the owner is destroyed or clears it.
// Without a ledger it does nothing (objects built outside a run, as in unit tests).
class MemoryClaim {
 public:
  MemoryClaim() = default;
  explicit MemoryClaim(MemoryLedger* ledger) : ledger_(ledger) {}
  ~MemoryClaim() { clear(); }
  MemoryClaim(const MemoryClaim&) = delete;
  MemoryClaim& operator=(const MemoryClaim&) = delete;
  MemoryClaim(MemoryClaim&& o) noexcept : ledger_(o.ledger_), held_(std::move(o.held_)) { o.held_.clear(); }
  MemoryClaim& operator=(MemoryClaim&& o) noexcept {
    if (this != &o) {
      clear();
      ledger_ = o.ledger_;
      held_ = std::move(o.held_);
      o.held_.clear();
    }
    return *this;
  }

  MemoryLedger* ledger() const { return ledger_; }
  void add(const std::string& kind, std::size_t bytes) {
    if (!ledger_ || bytes == 0) return;
    ledger_->add(kind, bytes);
    held_[kind] += bytes;
  }
  void clear() {
    if (ledger_)
      for (const auto& [kind, bytes] : held_) ledger_->remove(kind, bytes);
    held_.clear();
  }

 private:
  MemoryLedger* ledger_ = nullptr;
  std::map<std::string, std::size_t> held_;
};

}  // namespace strata
