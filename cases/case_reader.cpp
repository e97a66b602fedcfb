#include "cases/case_reader.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace sphfem {

bool Range::contains(double v) const
{
  if (!std::isfinite(v)) return false;
  if (lower_open ? !(v > lower) : !(v >= lower)) return false;
  if (upper_open ? !(v < upper) : !(v <= upper)) return false;
  return true;
}

std::string Range::describe() const
{
  const bool lo_inf = std::isinf(lower), hi_inf = std::isinf(upper);
  if (lo_inf && hi_inf) return "a finite number";
  if (hi_inf) return fmt::format("a number {} {}", lower_open ? ">" : ">=", lower);
  if (lo_inf) return fmt::format("a number {} {}", upper_open ? "<" : "<=", upper);
  return fmt::format("a number in {}{}, {}{}", lower_open ? "(" : "[", lower, upper, upper_open ? ")" : "]");
}

namespace {

const char* type_name(const toml::node& n)
{
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    default: return "a date/time";
  }
}

std::string join(const std::vector<std::string>& v)
{
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::string("\"") + v[i] + "\"";
  return s;
}

void apply_override(toml::table& table, const std::string& file, const std::string& assignment)
{
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw CaseError(fmt::format("{}: --set '{}': expected section.key=value", file, assignment));
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  toml::node_view<toml::node> dummy;
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    parsed.insert("v", value);  // a bare word: take it as a string
  }
  // Walk/create the tables on the path.
  toml::table* t = &table;
  std::size_t start = 0;
  for (;;) {
    const auto dot = key.find('.', start);
    if (dot == std::string::npos) break;
    const std::string part = key.substr(start, dot - start);
    auto* next = t->get(part);
    if (!next) {
      t->insert(part, toml::table{});
      next = t->get(part);
    }
    if (!next->is_table())
      throw CaseError(fmt::format("{}: --set '{}': '{}' is not a table", file, assignment, part));
    t = next->as_table();
    start = dot + 1;
  }
  t->insert_or_assign(key.substr(start), *parsed.get("v"));
}

std::size_t edit_distance(const std::string& a, const std::string& b)
{
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
      diag = up;
    }
  }
  return row[b.size()];
}

void collect_leaves(const toml::table& t, const std::string& prefix, std::vector<std::string>& out)
{
  for (const auto& [k, v] : t) {
    const std::string path = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table())
      collect_leaves(*v.as_table(), path, out);
    else
      out.push_back(path);
  }
}

}  // namespace

CaseReader CaseReader::from_file(const std::string& path, const std::vector<std::string>& overrides)
{
  toml::table t;
  try {
    t = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source();
    throw CaseError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, src.begin.line, src.begin.column,
                                e.description()));
  }
  for (const auto& o : overrides) apply_override(t, path, o);
  return CaseReader(path, std::move(t));
}

CaseReader CaseReader::from_string(const std::string& text, const std::string& display_name,
                                   const std::vector<std::string>& overrides)
{
  toml::table t;
  try {
    t = toml::parse(text, display_name);
  } catch (const toml::parse_error& e) {
    throw CaseError(fmt::format("{}:{}: TOML syntax error: {}", display_name, e.source().begin.line, e.description()));
  }
  for (const auto& o : overrides) apply_override(t, display_name, o);
  return CaseReader(display_name, std::move(t));
}

void CaseReader::fail(const std::string& key, const std::string& message) const
{
  // A missing key is often a misspelt one: name the unread keys of the same section.
  std::string hint;
  if (message.rfind("missing", 0) == 0) {
    std::vector<std::string> leaves;
    collect_leaves(table_, "", leaves);
    const std::string section = key.substr(0, key.rfind('.') + 1);
    for (const auto& k : leaves)
      if (k.rfind(section, 0) == 0 && edit_distance(k, key) <= 2 &&
          std::find(consumed_.begin(), consumed_.end(), k) == consumed_.end())
        hint += fmt::format("{}'{}'", hint.empty() ? " (the file has the unknown key " : ", ", k);
    if (!hint.empty()) hint += ": misspelt?)";
  }
  throw CaseError(fmt::format("{}: key '{}': {}{}", file_, key, message, hint));
}

bool CaseReader::has(const std::string& key) const
{
  const auto v = table_.at_path(key);
  return v && !v.is_table();
}

const toml::node* CaseReader::lookup(const std::string& key)
{
  if (std::find(consumed_.begin(), consumed_.end(), key) == consumed_.end()) consumed_.push_back(key);
  const auto v = table_.at_path(key);
  if (!v) return nullptr;
  if (v.is_table()) fail(key, "expected a value, found a table");
  return v.node();
}

void CaseReader::record(const std::string& key, const std::string& unit, const std::string& meaning,
                        const std::string& value, bool defaulted)
{
  auto it = std::find_if(records_.begin(), records_.end(), [&](const KeyRecord& r) { return r.key == key; });
  if (it != records_.end())
    *it = {key, unit, meaning, value, defaulted};
  else
    records_.push_back({key, unit, meaning, value, defaulted});
}

double CaseReader::checked_real(const std::string& key, const toml::node& node, Range r)
{
  double v;
  if (const auto* f = node.as_floating_point())
    v = f->get();
  else if (const auto* i = node.as_integer())
    v = static_cast<double>(i->get());
  else
    fail(key, fmt::format("expected {}, found {}", r.describe(), type_name(node)));
  if (!r.contains(v)) fail(key, fmt::format("expected {}, found {}", r.describe(), v));
  return v;
}

double CaseReader::real(const std::string& key, const std::string& unit, const std::string& meaning, Range r)
{
  const toml::node* n = lookup(key);
  if (!n) fail(key, fmt::format("missing; expected {} [{}]: {}", r.describe(), unit, meaning));
  const double v = checked_real(key, *n, r);
  record(key, unit, meaning, fmt::format("{}", v), false);
  return v;
}

double CaseReader::real_or(const std::string& key, double fallback, const std::string& unit,
                           const std::string& meaning, Range r)
{
  const toml::node* n = lookup(key);
  const double v = n ? checked_real(key, *n, r) : fallback;
  record(key, unit, meaning, fmt::format("{}", v), n == nullptr);
  return v;
}

long CaseReader::integer(const std::string& key, const std::string& meaning, Range r)
{
  const toml::node* n = lookup(key);
  if (!n) fail(key, fmt::format("missing; expected an integer ({}): {}", r.describe(), meaning));
  const auto* i = n->as_integer();
  if (!i) fail(key, fmt::format("expected an integer, found {}", type_name(*n)));
  if (!r.contains(static_cast<double>(i->get())))
    fail(key, fmt::format("expected an integer, {}, found {}", r.describe(), i->get()));
  record(key, "-", meaning, fmt::format("{}", i->get()), false);
  return i->get();
}

long CaseReader::integer_or(const std::string& key, long fallback, const std::string& meaning, Range r)
{
  if (!table_.at_path(key)) {
    lookup(key);
    record(key, "-", meaning, fmt::format("{}", fallback), true);
    return fallback;
  }
  return integer(key, meaning, r);
}

bool CaseReader::boolean_or(const std::string& key, bool fallback, const std::string& meaning)
{
  const toml::node* n = lookup(key);
  bool v = fallback;
  if (n) {
    const auto* b = n->as_boolean();
    if (!b) fail(key, fmt::format("expected true or false, found {}", type_name(*n)));
    v = b->get();
  }
  record(key, "-", meaning, v ? "true" : "false", n == nullptr);
  return v;
}

std::string CaseReader::choice(const std::string& key, const std::vector<std::string>& options,
                               const std::string& meaning)
{
  const toml::node* n = lookup(key);
  if (!n) fail(key, fmt::format("missing; expected one of {}: {}", join(options), meaning));
  const auto* s = n->as_string();
  if (!s) fail(key, fmt::format("expected one of {}, found {}", join(options), type_name(*n)));
  if (std::find(options.begin(), options.end(), s->get()) == options.end())
    fail(key, fmt::format("expected one of {}, found \"{}\"", join(options), s->get()));
  record(key, "-", meaning, "\"" + s->get() + "\"", false);
  return s->get();
}

std::string CaseReader::choice_or(const std::string& key, const std::string& fallback,
                                  const std::vector<std::string>& options, const std::string& meaning)
{
  if (!table_.at_path(key)) {
    lookup(key);
    record(key, "-", meaning, "\"" + fallback + "\"", true);
    return fallback;
  }
  return choice(key, options, meaning);
}

std::string CaseReader::string_or(const std::string& key, const std::string& fallback, const std::string& meaning)
{
  const toml::node* n = lookup(key);
  std::string v = fallback;
  if (n) {
    const auto* s = n->as_string();
    if (!s) fail(key, fmt::format("expected a string, found {}", type_name(*n)));
    v = s->get();
  }
  record(key, "-", meaning, "\"" + v + "\"", n == nullptr);
  return v;
}

std::array<double, 3> CaseReader::vec3(const std::string& key, const std::string& unit, const std::string& meaning)
{
  const toml::node* n = lookup(key);
  if (!n) fail(key, fmt::format("missing; expected an array of 3 numbers [{}]: {}", unit, meaning));
  const auto* a = n->as_array();
  if (!a || a->size() != 3) fail(key, "expected an array of 3 numbers, e.g. [0.0, 1.0, 0.0]");
  std::array<double, 3> v;
  for (std::size_t i = 0; i < 3; ++i) {
    const toml::node& e = *a->get(i);
    if (const auto* f = e.as_floating_point())
      v[i] = f->get();
    else if (const auto* k = e.as_integer())
      v[i] = static_cast<double>(k->get());
    else
      fail(key, fmt::format("component {}: expected a number, found {}", i, type_name(e)));
    if (!std::isfinite(v[i])) fail(key, fmt::format("component {}: expected a finite number", i));
  }
  record(key, unit, meaning, fmt::format("[{}, {}, {}]", v[0], v[1], v[2]), false);
  return v;
}

std::array<double, 3> CaseReader::vec3_or(const std::string& key, const std::array<double, 3>& fallback,
                                          const std::string& unit, const std::string& meaning)
{
  if (!table_.at_path(key)) {
    lookup(key);
    record(key, unit, meaning, fmt::format("[{}, {}, {}]", fallback[0], fallback[1], fallback[2]), true);
    return fallback;
  }
  return vec3(key, unit, meaning);
}

std::vector<std::string> CaseReader::string_list_or(const std::string& key, const std::vector<std::string>& fallback,
                                                    const std::vector<std::string>& options,
                                                    const std::string& meaning)
{
  const toml::node* n = lookup(key);
  std::vector<std::string> v = fallback;
  if (n) {
    const auto* a = n->as_array();
    if (!a) fail(key, fmt::format("expected an array of strings from {}", join(options)));
    v.clear();
    for (const auto& e : *a) {
      const auto* s = e.as_string();
      if (!s || std::find(options.begin(), options.end(), s->get()) == options.end())
        fail(key, fmt::format("expected an array of strings from {}", join(options)));
      v.push_back(s->get());
    }
  }
  std::string text = "[";
  for (std::size_t i = 0; i < v.size(); ++i) text += (i ? ", \"" : "\"") + v[i] + "\"";
  record(key, "-", meaning, text + "]", n == nullptr);
  return v;
}

void CaseReader::finish() const
{
  std::vector<std::string> leaves;
  collect_leaves(table_, "", leaves);
  std::vector<std::string> unknown;
  for (const auto& k : leaves)
    if (std::find(consumed_.begin(), consumed_.end(), k) == consumed_.end()) unknown.push_back(k);
  if (unknown.empty()) return;
  std::string known;
  for (const auto& r : records_) known += "\n  " + r.key;
  throw CaseError(fmt::format("{}: unknown key{} {} (misspelt, or not used by this case); keys read for this case:{}",
                              file_, unknown.size() > 1 ? "s" : "", join(unknown), known));
}

toml::table CaseReader::resolved_table() const
{
  toml::table out;
  for (const auto& r : records_) {
    toml::table* t = &out;
    std::size_t start = 0;
    for (;;) {
      const auto dot = r.key.find('.', start);
      if (dot == std::string::npos) break;
      const std::string part = r.key.substr(start, dot - start);
      if (!t->get(part)) t->insert(part, toml::table{});
      t = t->get(part)->as_table();
      start = dot + 1;
    }
    toml::table parsed = toml::parse("v = " + r.value);
    t->insert_or_assign(r.key.substr(start), *parsed.get("v"));
  }
  return out;
}

}  // namespace sphfem
