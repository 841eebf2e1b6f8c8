// Parameter module: the schema of declared keys and the loader that turns a TOML file plus
// `--set section.key=value` overrides into checked, typed values (DESIGN.md §4 "Parameter files").
#include "strata/core/params.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "strata/core/error.hpp"

namespace strata {
namespace {

// ---------------------------------------------------------------------------------------------
// Text helpers

std::string to_lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

std::string trim(const std::string& s) {
  const char* space = " \t\r\n";
  const std::size_t b = s.find_first_not_of(space);
  if (b == std::string::npos) return "";
  const std::size_t e = s.find_last_not_of(space);
  return s.substr(b, e - b + 1);
}

// Collapses line breaks and runs of white space so that a diagnostic stays on one line.
std::string one_line(std::string_view s) {
  std::string out;
  bool pending_space = false;
  for (char c : s) {
    if (c == '\n' || c == '\r' || c == '\t' || c == ' ') {
      pending_space = !out.empty();
      continue;
    }
    if (pending_space) out += ' ';
    pending_space = false;
    out += c;
  }
  return out;
}

// Optimal-string-alignment (restricted Damerau-Levenshtein) distance, ignoring case.
std::size_t edit_distance(const std::string& a_in, const std::string& b_in) {
  const std::string a = to_lower(a_in), b = to_lower(b_in);
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

// Whether `word` is close enough to a candidate `distance` edits away to be worth suggesting.
bool is_close(std::size_t distance, const std::string& word) {
  return distance <= std::max<std::size_t>(2, word.size() / 3) && distance < word.size();
}

// The closest of `candidates` to `word`, or "" if none is close.
std::string closest(const std::string& word, const std::vector<std::string>& candidates) {
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(word, c);
    if (is_close(d, word) && d < best_distance) {
      best = c;
      best_distance = d;
    }
  }
  return best;
}

// "a.b.c" -> ("a.b", "c"); a key without a dot has an empty section.
std::pair<std::string, std::string> split_key(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  if (dot == std::string::npos) return {"", key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

// Shortest text that reads back to the same double ("1", "0.1", "1e+20").
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A double in TOML syntax: always with a '.' or an exponent so that it stays a real.
std::string toml_real(double v) {
  std::string s = shortest(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 'n': inf, nan
  return s;
}

// A TOML basic string.
std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\t': out += "\\t"; break;
      case '\n': out += "\\n"; break;
      case '\f': out += "\\f"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04X", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// One component of a TOML key: bare when it may be, quoted otherwise.
std::string toml_key(const std::string& k) {
  const bool bare = !k.empty() && std::all_of(k.begin(), k.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
  return bare ? k : quote(k);
}

// A dotted path as a TOML table name: each component bare or quoted.
std::string toml_path(const std::string& dotted) {
  std::string out;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    out += toml_key(dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return out;
    out += '.';
    start = dot + 1;
  }
}

std::string truncate(std::string s, std::size_t max = 60) {
  if (s.size() > max) s = s.substr(0, max - 3) + "...";
  return s;
}

// A value as TOML text (`toml`) or as a message shows it (reals in shortest form, "1" not "1.0").
std::string render(const ParamValue& v, bool toml) {
  const auto real = [toml](double x) { return toml ? toml_real(x) : shortest(x); };
  const auto list = [](const auto& xs, const auto& one) {
    std::string out = "[";
    for (std::size_t i = 0; i < xs.size(); ++i) out += (i ? ", " : "") + one(xs[i]);
    return out + "]";
  };
  const auto integer = [](std::int64_t x) { return std::to_string(x); };
  switch (v.index()) {
    case 0: return std::get<bool>(v) ? "true" : "false";
    case 1: return integer(std::get<std::int64_t>(v));
    case 2: return real(std::get<double>(v));
    case 3: return quote(std::get<std::string>(v));
    case 4: return list(std::get<std::vector<std::int64_t>>(v), integer);
    case 5: return list(std::get<std::vector<double>>(v), real);
    default: return list(std::get<std::vector<std::string>>(v), quote);
  }
}

// ---------------------------------------------------------------------------------------------
// Describing what the file holds and what a key expects

std::string node_kind(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a real number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
    case toml::node_type::array: return "a list";
    case toml::node_type::table: return "a table";
    default: return "a value";
  }
}

std::string node_text(const toml::node& n) {
  if (const auto* s = n.as_string()) return quote(s->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* r = n.as_floating_point()) return toml_real(r->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < a->size(); ++i) out += (i ? ", " : "") + node_text(*a->get(i));
    return out + "]";
  }
  std::ostringstream os;
  if (const auto* d = n.as_date()) os << d->get();
  if (const auto* t = n.as_time()) os << t->get();
  if (const auto* dt = n.as_date_time()) os << dt->get();
  if (n.is_table()) os << "{...}";
  return os.str();
}

// "a string (\"abc\")"; a table is not shown.
std::string node_got(const toml::node& n) {
  if (n.is_table()) return node_kind(n);
  return node_kind(n) + " (" + truncate(node_text(n)) + ")";
}

std::string expected(const ParamSpec& s) {
  const bool one = s.length == 1;
  const std::string count = s.length >= 0 ? std::to_string(s.length) + " " : "";
  switch (s.type) {
    case ParamType::Bool: return "a boolean";
    case ParamType::Int: return "an integer";
    case ParamType::Real: return "a real number";
    case ParamType::String: return "a string";
    case ParamType::IntList: return "a list of " + count + (one ? "integer" : "integers");
    case ParamType::RealList: return "a list of " + count + (one ? "real number" : "real numbers");
    case ParamType::StringList: return "a list of " + count + (one ? "string" : "strings");
  }
  return "a value";
}

// ---------------------------------------------------------------------------------------------
// Converting a TOML node to the declared type

std::optional<bool> as_bool(const toml::node& n) {
  if (const auto* b = n.as_boolean()) return b->get();
  return std::nullopt;
}
std::optional<std::int64_t> as_int(const toml::node& n) {
  if (const auto* i = n.as_integer()) return i->get();
  return std::nullopt;
}
std::optional<double> as_real(const toml::node& n) {  // an integer is widened
  if (const auto* r = n.as_floating_point()) return r->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  return std::nullopt;
}
std::optional<std::string> as_string(const toml::node& n) {
  if (const auto* s = n.as_string()) return s->get();
  return std::nullopt;
}

template <class T, class Elem>
bool convert_list(const toml::node& n, const ParamSpec& spec, Elem elem, ParamValue& out, std::string& why) {
  const toml::array* a = n.as_array();
  if (a == nullptr) {
    why = "expected " + expected(spec) + ", got " + node_got(n);
    return false;
  }
  std::vector<T> values;
  values.reserve(a->size());
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const std::optional<T> x = elem(e);
    if (!x) {
      why = "expected " + expected(spec) + ", element " + std::to_string(i + 1) + " is " + node_got(e);
      return false;
    }
    values.push_back(*x);
  }
  if (spec.length >= 0 && values.size() != static_cast<std::size_t>(spec.length)) {
    why = "expected " + std::to_string(spec.length) + (spec.length == 1 ? " value" : " values") + ", got " +
          std::to_string(values.size());
    return false;
  }
  out = std::move(values);
  return true;
}

// Converts `n` to the spec's type into `out`, or says why it cannot.
bool convert(const toml::node& n, const ParamSpec& spec, ParamValue& out, std::string& why) {
  const auto scalar = [&](auto x) {
    if (!x) {
      why = "expected " + expected(spec) + ", got " + node_got(n);
      return false;
    }
    out = *x;
    return true;
  };
  switch (spec.type) {
    case ParamType::Bool: return scalar(as_bool(n));
    case ParamType::Int: return scalar(as_int(n));
    case ParamType::Real: return scalar(as_real(n));
    case ParamType::String: return scalar(as_string(n));
    case ParamType::IntList: return convert_list<std::int64_t>(n, spec, as_int, out, why);
    case ParamType::RealList: return convert_list<double>(n, spec, as_real, out, why);
    case ParamType::StringList: return convert_list<std::string>(n, spec, as_string, out, why);
  }
  why = "unsupported parameter type";
  return false;
}

std::string join(const std::vector<std::string>& xs, const char* sep) {
  std::string out;
  for (std::size_t i = 0; i < xs.size(); ++i) out += (i ? sep : "") + xs[i];
  return out;
}

// Checks choices and the spec's check function; "" when the value is acceptable.
std::string validate(const ParamSpec& spec, const ParamValue& v) {
  if (!spec.choices.empty()) {
    const auto bad = [&](const std::string& x, const std::string& which) {
      std::string why = "unknown value " + quote(x) + which + " (choose one of: " + join(spec.choices, ", ");
      const std::string near = closest(x, spec.choices);
      if (!near.empty()) why += "; did you mean " + quote(near) + "?";
      return why + ")";
    };
    const auto allowed = [&](const std::string& x) {
      return std::find(spec.choices.begin(), spec.choices.end(), x) != spec.choices.end();
    };
    if (const auto* s = std::get_if<std::string>(&v); s && !allowed(*s)) return bad(*s, "");
    if (const auto* l = std::get_if<std::vector<std::string>>(&v)) {
      for (std::size_t i = 0; i < l->size(); ++i) {
        if (!allowed((*l)[i])) return bad((*l)[i], " in element " + std::to_string(i + 1));
      }
    }
  }
  if (spec.check) {
    const std::string why = spec.check(v);
    if (!why.empty()) return one_line(why) + " (got " + truncate(render(v, false)) + ")";
  }
  return "";
}

std::string unknown_key(const ParamSchema& schema, const std::string& key) {
  const std::string near = schema.suggest(key);
  return near.empty() ? "unknown key" : "unknown key (did you mean " + near + "?)";
}

// A leaf of the TOML tree: its dotted key, its node and where the key stands in the file.
struct Leaf {
  std::string key;
  const toml::node* node;
  std::uint32_t line;
  std::uint32_t column;
};

// Flattens nested tables into dotted keys; arrays are leaves, and so is a table at a declared key
// (it is then reported as the wrong type).
void collect(const toml::table& table, const std::string& prefix, const ParamSchema& schema,
             std::vector<Leaf>& out) {
  for (auto&& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const toml::source_region& src = k.source().begin.line != 0 ? k.source() : node.source();
    const toml::table* sub = node.as_table();
    if (sub != nullptr && schema.find(key) == nullptr) {
      collect(*sub, key, schema, out);
    } else {
      out.push_back({key, &node, src.begin.line, src.begin.column});
    }
  }
}

// Parses one "section.key=value" override into its key and checked value.
std::pair<std::string, ParamValue> parse_override(const std::string& arg, const ParamSchema& schema) {
  const std::size_t eq = arg.find('=');
  const std::string key = trim(arg.substr(0, eq));
  if (eq == std::string::npos || key.empty()) {
    throw InputError("--set " + one_line(arg) + ": expected section.key=value");
  }
  const std::string at = "--set " + one_line(key);
  const ParamSpec* spec = schema.find(key);
  if (spec == nullptr) throw InputError(at + ": " + unknown_key(schema, key));

  const std::string text = trim(arg.substr(eq + 1));
  toml::table parsed;
  const toml::node* node = nullptr;
  try {
    const std::string doc = "v = " + text;
    parsed = toml::parse(std::string_view(doc), std::string_view("--set"));
    if (parsed.size() == 1) node = parsed.get("v");
  } catch (const toml::parse_error&) {
    node = nullptr;
  }
  // Not TOML (or a bare word for a string key such as an output directory "2024"): a string.
  const toml::value<std::string> bare(text);
  if (node == nullptr || (spec->type == ParamType::String && !node->is_string())) node = &bare;

  ParamValue value;
  std::string why;
  if (!convert(*node, *spec, value, why)) throw InputError(at + ": " + why);
  why = validate(*spec, value);
  if (!why.empty()) throw InputError(at + ": " + why);
  return {key, std::move(value)};
}

// A numeric check over a number or every element of a list of numbers.
template <class Ok>
ParamCheck numeric_check(const std::string& reason, Ok ok) {
  return [reason, ok](const ParamValue& v) -> std::string {
    if (const auto* i = std::get_if<std::int64_t>(&v)) return ok(static_cast<double>(*i)) ? "" : reason;
    if (const auto* r = std::get_if<double>(&v)) return ok(*r) ? "" : reason;
    if (const auto* li = std::get_if<std::vector<std::int64_t>>(&v)) {
      for (std::int64_t x : *li) {
        if (!ok(static_cast<double>(x))) return "every value " + reason;
      }
    }
    if (const auto* lr = std::get_if<std::vector<double>>(&v)) {
      for (double x : *lr) {
        if (!ok(x)) return "every value " + reason;
      }
    }
    return "";
  };
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Schema

void ParamSchema::declare(ParamSpec spec) {
  const std::string& key = spec.key;
  if (key.empty() || key.front() == '.' || key.back() == '.' || key.find("..") != std::string::npos) {
    throw std::logic_error("parameter key \"" + key + "\" is not a dotted name");
  }
  if (index_.count(key) != 0) throw std::logic_error("parameter " + key + " declared twice");
  // A key cannot also be the table of other keys ("a.b" and "a.b.c"): TOML could not hold both.
  // (Compared in place: building "key." for each of some hundred keys was a tenth of a short run.)
  const auto inside = [](const std::string& child, const std::string& table) {
    return child.size() > table.size() && child[table.size()] == '.' && child.compare(0, table.size(), table) == 0;
  };
  for (const ParamSpec& s : specs_) {
    if (inside(s.key, key) || inside(key, s.key)) {
      throw std::logic_error("parameter " + key + " clashes with " + s.key);
    }
  }
  if (spec.default_value) {
    ParamValue& d = *spec.default_value;
    // An integer literal for a real key is widened (ParamValue{1} holds an int64).
    if (spec.type == ParamType::Real && std::holds_alternative<std::int64_t>(d)) {
      d = static_cast<double>(std::get<std::int64_t>(d));
    }
    if (spec.type == ParamType::RealList && std::holds_alternative<std::vector<std::int64_t>>(d)) {
      const auto& ints = std::get<std::vector<std::int64_t>>(d);
      d = std::vector<double>(ints.begin(), ints.end());
    }
    if (d.index() != static_cast<std::size_t>(spec.type)) {
      throw std::logic_error("parameter " + key + ": default value is not of type " + type_name(spec.type));
    }
  }
  index_.emplace(key, specs_.size());
  specs_.push_back(std::move(spec));
}

const ParamSpec* ParamSchema::find(const std::string& key) const {
  const auto it = index_.find(key);
  return it == index_.end() ? nullptr : &specs_[it->second];
}

std::string ParamSchema::suggest(const std::string& key) const {
  // The closest key by the whole dotted name or, within the same section, by the last component.
  const auto [section, name] = split_key(key);
  std::string best;
  std::size_t best_distance = std::string::npos;
  for (const ParamSpec& s : specs_) {
    std::size_t d = std::string::npos;
    const std::size_t full = edit_distance(key, s.key);
    if (is_close(full, key)) d = full;
    const auto [s_section, s_name] = split_key(s.key);
    if (s_section == section) {
      const std::size_t last = edit_distance(name, s_name);
      if (is_close(last, name)) d = std::min(d, last);
    }
    if (d < best_distance) {
      best = s.key;
      best_distance = d;
    }
  }
  if (!best.empty()) return best;
  // The same name in another section ("hydro.cfl" for "time.cfl").
  for (const ParamSpec& s : specs_) {
    if (!name.empty() && to_lower(split_key(s.key).second) == to_lower(name)) return s.key;
  }
  return "";
}

std::string ParamSchema::markdown() const {
  const auto cell = [](const std::string& s) {
    std::string out;
    for (char c : one_line(s)) {
      if (c == '|') out += '\\';
      out += c;
    }
    return out;
  };
  const auto code = [&cell](const std::string& s) {
    std::string out(1, '`');
    out.append(cell(s)).push_back('`');
    return out;
  };
  std::map<std::string, std::vector<const ParamSpec*>> sections;  // sorted; keys in declaration order
  for (const ParamSpec& s : specs_) sections[split_key(s.key).first].push_back(&s);

  std::string md = "# Parameter reference\n\n";
  md += "Every key a parameter file may set, by section. A key without a default is required; any key\n";
  md += "can be overridden on the command line with `--set section.key=value`.\n";
  for (const auto& [section, specs] : sections) {
    md += "\n## " + (section.empty() ? std::string("(top level)") : "[" + section + "]") + "\n\n";
    md += "| key | type | default | description |\n";
    md += "| --- | --- | --- | --- |\n";
    for (const ParamSpec* s : specs) {
      std::string type = type_name(s->type);
      if (s->length >= 0) type += " (" + std::to_string(s->length) + ")";
      const std::string def = s->default_value ? code(to_string(*s->default_value)) : "*required*";
      std::string doc = cell(s->doc);
      if (!s->choices.empty()) {
        std::vector<std::string> quoted;
        for (const std::string& c : s->choices) quoted.push_back(code(c));
        doc += doc.empty() ? "One of " : "; one of ";
        doc += join(quoted, ", ");
      }
      md += "| " + code(s->key) + " | " + type + " | " + def + " | " + doc + " |\n";
    }
  }
  return md;
}

ParamCheck check_greater(double bound) {
  return numeric_check("must be > " + shortest(bound), [bound](double x) { return x > bound; });
}

ParamCheck check_at_least(double bound) {
  return numeric_check("must be >= " + shortest(bound), [bound](double x) { return x >= bound; });
}

ParamCheck check_range(double lo, double hi) {
  return numeric_check("must be in [" + shortest(lo) + ", " + shortest(hi) + "]",
                       [lo, hi](double x) { return x >= lo && x <= hi; });
}

// ---------------------------------------------------------------------------------------------
// Loading

Params Params::load(const std::string& path, const ParamSchema& schema, const std::vector<std::string>& overrides) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open parameter file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read parameter file");
  return parse(text.str(), path, schema, overrides);
}

Params Params::parse(const std::string& toml_text, const std::string& source_name, const ParamSchema& schema,
                     const std::vector<std::string>& overrides) {
  Params p;
  p.source_ = source_name;
  p.schema_ = &schema;

  toml::table root;
  try {
    root = toml::parse(std::string_view(toml_text), std::string_view(source_name));
  } catch (const toml::parse_error& e) {
    const toml::source_position& at = e.source().begin;
    throw InputError(source_name + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                     ": invalid TOML: " + one_line(e.description()));
  }

  // A key an override replaces keeps its type check but not its value check: the file value is
  // never used.
  std::set<std::string> overridden;
  for (const std::string& o : overrides) {
    if (const std::size_t eq = o.find('='); eq != std::string::npos) overridden.insert(trim(o.substr(0, eq)));
  }

  std::vector<Leaf> leaves;
  collect(root, "", schema, leaves);
  std::stable_sort(leaves.begin(), leaves.end(), [](const Leaf& a, const Leaf& b) {
    return a.line != b.line ? a.line < b.line : a.column < b.column;
  });
  for (const Leaf& leaf : leaves) {
    const std::string at = source_name + ":" + std::to_string(leaf.line);
    const ParamSpec* spec = schema.find(leaf.key);
    if (spec == nullptr) throw InputError(at + ": " + leaf.key + ": " + unknown_key(schema, leaf.key));
    ParamValue value;
    std::string why;
    if (!convert(*leaf.node, *spec, value, why)) throw InputError(at + ": " + leaf.key + ": " + why);
    if (overridden.count(leaf.key) == 0) {
      why = validate(*spec, value);
      if (!why.empty()) throw InputError(at + ": " + leaf.key + ": " + why);
    }
    p.entries_[leaf.key] = Entry{std::move(value), at, true};
  }

  for (const std::string& o : overrides) {
    auto [key, value] = parse_override(o, schema);
    p.entries_[key] = Entry{std::move(value), "--set", true};
  }

  for (const ParamSpec& spec : schema.specs()) {
    if (p.entries_.count(spec.key) != 0) continue;
    if (!spec.default_value) throw InputError(source_name + ": " + spec.key + ": required key is missing");
    p.entries_[spec.key] = Entry{*spec.default_value, "default", false};
  }
  return p;
}

// ---------------------------------------------------------------------------------------------
// Access

bool Params::has(const std::string& key) const { return entries_.count(key) != 0; }

bool Params::given(const std::string& key) const {
  const auto it = entries_.find(key);
  return it != entries_.end() && it->second.given;
}

const ParamValue& Params::value(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw std::out_of_range("unknown parameter " + key);
  return it->second.value;
}

namespace {

const char* held_type(const ParamValue& v) { return type_name(static_cast<ParamType>(v.index())); }

template <class T>
const T& get_as(const ParamValue& v, const std::string& key, ParamType want) {
  if (const T* x = std::get_if<T>(&v)) return *x;
  throw std::logic_error("parameter " + key + " has type " + held_type(v) + ", not " + type_name(want));
}

}  // namespace

bool Params::get_bool(const std::string& key) const { return get_as<bool>(value(key), key, ParamType::Bool); }

std::int64_t Params::get_int(const std::string& key) const {
  return get_as<std::int64_t>(value(key), key, ParamType::Int);
}

double Params::get_real(const std::string& key) const {
  const ParamValue& v = value(key);
  if (const auto* i = std::get_if<std::int64_t>(&v)) return static_cast<double>(*i);
  return get_as<double>(v, key, ParamType::Real);
}

const std::string& Params::get_string(const std::string& key) const {
  return get_as<std::string>(value(key), key, ParamType::String);
}

std::vector<std::int64_t> Params::get_int_list(const std::string& key) const {
  return get_as<std::vector<std::int64_t>>(value(key), key, ParamType::IntList);
}

std::vector<double> Params::get_real_list(const std::string& key) const {
  const ParamValue& v = value(key);
  if (const auto* ints = std::get_if<std::vector<std::int64_t>>(&v)) {
    return std::vector<double>(ints->begin(), ints->end());
  }
  return get_as<std::vector<double>>(v, key, ParamType::RealList);
}

std::vector<std::string> Params::get_string_list(const std::string& key) const {
  return get_as<std::vector<std::string>>(value(key), key, ParamType::StringList);
}

std::string Params::where(const std::string& key) const {
  const auto it = entries_.find(key);
  if (it == entries_.end()) throw std::out_of_range("unknown parameter " + key);
  return it->second.where;
}

void Params::fail(const std::string& key, const std::string& message) const {
  // A default value has no line of its own: name the file it was resolved for.
  const auto it = entries_.find(key);
  const std::string at = it != entries_.end() && it->second.given ? it->second.where : source_;
  // An override reads "--set KEY: ..." like every other diagnostic about an override.
  throw InputError(at + (at == "--set" ? " " : ": ") + key + ": " + one_line(message));
}

std::vector<std::string> Params::given_keys() const {
  std::vector<std::string> keys;
  for (const auto& [key, entry] : entries_) {
    if (entry.given) keys.push_back(key);
  }
  return keys;
}

std::string Params::resolved_toml() const {
  // section -> lines "name = value"; the top level (no section) comes first.
  std::map<std::string, std::vector<std::string>> sections;
  for (const auto& [key, entry] : entries_) {
    const auto [section, name] = split_key(key);
    sections[section].push_back(toml_key(name) + " = " + to_string(entry.value));
  }
  std::string out;
  for (const auto& [section, lines] : sections) {
    if (!out.empty()) out += '\n';
    if (!section.empty()) out += "[" + toml_path(section) + "]\n";
    for (const std::string& line : lines) out += line + '\n';
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Formatting

std::string to_string(const ParamValue& v) { return render(v, true); }

const char* type_name(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "int";
    case ParamType::Real: return "real";
    case ParamType::String: return "string";
    case ParamType::IntList: return "int list";
    case ParamType::RealList: return "real list";
    case ParamType::StringList: return "string list";
  }
  return "unknown";
}

}  // namespace strata
