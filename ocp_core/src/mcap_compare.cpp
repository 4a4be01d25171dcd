#include <ocp/mcap_compare.hpp>

#include <ocp/config_node.hpp>
#include <ocp/error.hpp>
#include <ocp/idl_cdr.hpp>
#include <ocp/mcap.hpp>

#include <fnmatch.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <set>
#include <sstream>

namespace ocp {
namespace {

bool glob(const std::string& pattern, const std::string& s) {
  return fnmatch(pattern.c_str(), s.c_str(), 0) == 0;
}

double number(const ConfigNode& n, const std::string& key) {
  if (n.is_scalar()) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(n.text().c_str(), &end);
    if (end != n.text().c_str() && *end == '\0' && errno == 0 && v >= 0.0 && std::isfinite(v)) return v;
  }
  throw ConfigError(Diagnostic{n.loc(), key, "a number >= 0", n.describe()});
}

FieldTolerance tolerance(const ConfigNode& n, const std::string& key) {
  FieldTolerance t;
  if (n.is_scalar() && n.text() == "ignore") {
    t.ignore = true;
    return t;
  }
  if (!n.is_map()) throw ConfigError(Diagnostic{n.loc(), key, "ignore, or a map {abs: A, rel: R}", n.describe()});
  for (const auto& e : n.entries()) {
    if (e.key == "abs") t.abs = number(e.value, key + ".abs");
    else if (e.key == "rel") t.rel = number(e.value, key + ".rel");
    else throw ConfigError(Diagnostic{e.key_loc, key + "." + e.key, "abs or rel", "'" + e.key + "'"});
  }
  return t;
}

bool parse_number(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}

std::string time_text(std::uint64_t ns) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.3f s", static_cast<double>(ns) * 1e-9);
  return buf;
}

struct Message {
  std::uint64_t log_time_ns;
  std::uint16_t schema_id;
  std::vector<std::uint8_t> data;
};

struct Side {
  std::unique_ptr<McapReader> reader;
  std::map<std::uint16_t, std::unique_ptr<idl::Schema>> parsed;  // by schema id
  std::map<std::string, const McapChannel*> by_topic;

  explicit Side(const std::string& path) : reader(std::make_unique<McapReader>(path)) {
    for (const auto& [id, ch] : reader->channels()) by_topic[ch.topic] = &ch;
  }
  const McapSchema* schema(std::uint16_t id) const {
    const auto it = reader->schemas().find(id);
    return it == reader->schemas().end() ? nullptr : &it->second;
  }
  const idl::Schema& idl(std::uint16_t id) {
    auto& p = parsed[id];
    if (!p) p = std::make_unique<idl::Schema>(idl::Schema::parse(schema(id)->data));
    return *p;
  }
  std::vector<Message> messages(const std::string& topic) const {
    std::vector<Message> out;
    McapReadFilter f;
    f.topics = {topic};
    reader->read(f, [&](const McapMessageView& m) {
      out.push_back(Message{m.log_time_ns, m.channel->schema_id, std::vector<std::uint8_t>(m.data, m.data + m.size)});
    });
    std::stable_sort(out.begin(), out.end(), [](const Message& x, const Message& y) { return x.log_time_ns < y.log_time_ns; });
    return out;
  }
};

/// Compares two decoded values; the first field out of tolerance goes to `first`.
void compare_values(const idl::Value& a, const idl::Value& b, const std::string& path,
                    const std::string& topic, const CompareTolerances& tol, TopicComparison& stats,
                    std::optional<Divergence>& first) {
  if (first) return;
  if (a.kind != b.kind) {
    first = Divergence{topic, 0, 0, path, "", "", "the values have different shapes"};
    return;
  }
  switch (a.kind) {
    case idl::Value::Kind::kScalar: {
      const FieldTolerance t = tol.rule(topic, path);
      if (t.ignore) return;
      double x = 0, y = 0;
      if (!a.is_string && !b.is_string && parse_number(a.scalar, &x) && parse_number(b.scalar, &y)) {
        const double d = std::fabs(x - y);
        if (std::isfinite(d)) stats.max_abs_difference = std::max(stats.max_abs_difference, d);
        const bool same = (x == y) || (std::isnan(x) && std::isnan(y)) ||
                          d <= t.abs + t.rel * std::max(std::fabs(x), std::fabs(y));
        if (!same) {
          std::ostringstream w;
          w << "differs by " << d << " (tolerance abs " << t.abs << ", rel " << t.rel << ")";
          first = Divergence{topic, 0, 0, path, a.scalar, b.scalar, w.str()};
        }
      } else if (a.scalar != b.scalar) {
        first = Divergence{topic, 0, 0, path, a.scalar, b.scalar, "the values differ"};
      }
      return;
    }
    case idl::Value::Kind::kList: {
      if (tol.rule(topic, path).ignore) return;
      if (a.items.size() != b.items.size()) {
        first = Divergence{topic, 0, 0, path + " (length)", std::to_string(a.items.size()),
                           std::to_string(b.items.size()), "the sequences have different lengths"};
        return;
      }
      for (std::size_t i = 0; i < a.items.size() && !first; ++i)
        compare_values(a.items[i], b.items[i], path + "[" + std::to_string(i) + "]", topic, tol, stats, first);
      return;
    }
    case idl::Value::Kind::kMap: {
      for (std::size_t i = 0; i < a.fields.size() && !first; ++i) {
        const std::string p = path.empty() ? a.fields[i].first : path + "." + a.fields[i].first;
        if (i >= b.fields.size() || b.fields[i].first != a.fields[i].first) {
          first = Divergence{topic, 0, 0, p, a.fields[i].first, i < b.fields.size() ? b.fields[i].first : "",
                             "the types have different members"};
          return;
        }
        compare_values(a.fields[i].second, b.fields[i].second, p, topic, tol, stats, first);
      }
      return;
    }
  }
}

}  // namespace

CompareTolerances CompareTolerances::load(const std::string& path) {
  const ConfigNode root = parse_yaml_file(path);  // throws ConfigError with the location
  CompareTolerances t;
  if (root.is_null()) return t;
  if (!root.is_map()) throw ConfigError(Diagnostic{root.loc(), "", "a map (default, ignore_topics, topics)", root.describe()});
  for (const auto& e : root.entries()) {
    if (e.key == "default") {
      t.default_tolerance = tolerance(e.value, "default");
    } else if (e.key == "ignore_topics") {
      if (!e.value.is_sequence()) throw ConfigError(Diagnostic{e.value.loc(), "ignore_topics", "a list of topic globs", e.value.describe()});
      for (const auto& item : e.value.items()) {
        if (!item.is_scalar()) throw ConfigError(Diagnostic{item.loc(), "ignore_topics", "a topic glob", item.describe()});
        t.ignore_topics.push_back(item.text());
      }
    } else if (e.key == "topics") {
      if (!e.value.is_map()) throw ConfigError(Diagnostic{e.value.loc(), "topics", "a map of topic: {field: tolerance}", e.value.describe()});
      for (const auto& te : e.value.entries()) {
        std::vector<std::pair<std::string, FieldTolerance>> fields;
        const std::string key = "topics." + te.key;
        if (te.value.is_scalar()) {
          fields.emplace_back("", tolerance(te.value, key));
          if (!fields.back().second.ignore)
            throw ConfigError(Diagnostic{te.value.loc(), key, "ignore, or a map of field: tolerance", te.value.describe()});
        } else if (te.value.is_map()) {
          for (const auto& fe : te.value.entries()) fields.emplace_back(fe.key, tolerance(fe.value, key + "." + fe.key));
        } else {
          throw ConfigError(Diagnostic{te.value.loc(), key, "ignore, or a map of field: tolerance", te.value.describe()});
        }
        t.topics.emplace_back(te.key, std::move(fields));
      }
    } else {
      throw ConfigError(Diagnostic{e.key_loc, e.key, "default, ignore_topics or topics", "'" + e.key + "'"});
    }
  }
  return t;
}

bool CompareTolerances::topic_ignored(const std::string& topic) const {
  for (const auto& g : ignore_topics)
    if (glob(g, topic)) return true;
  for (const auto& [pattern, fields] : topics)
    if (glob(pattern, topic))
      for (const auto& [f, t] : fields)
        if (f.empty() && t.ignore) return true;
  return false;
}

FieldTolerance CompareTolerances::rule(const std::string& topic, const std::string& field) const {
  for (const auto& [pattern, fields] : topics) {
    if (!glob(pattern, topic)) continue;
    const FieldTolerance* best = nullptr;
    std::size_t best_len = 0;
    for (const auto& [f, t] : fields) {
      if (f.empty()) continue;
      // A rule covers the field itself, its elements ("mean" -> "mean[3]") and its members
      // ("header" -> "header.seq").
      const bool covers = glob(f, field) ||
                          (field.size() > f.size() && field.compare(0, f.size(), f) == 0 &&
                           (field[f.size()] == '[' || field[f.size()] == '.'));
      if (covers && f.size() >= best_len) {
        best = &t;
        best_len = f.size();
      }
    }
    if (best != nullptr) return *best;
    return default_tolerance;
  }
  return default_tolerance;
}

CompareResult compare_recordings(const std::string& a_path, const std::string& b_path,
                                 const CompareTolerances& tol) {
  Side a(a_path), b(b_path);
  CompareResult result;
  std::set<std::string> topics;
  for (const auto& [t, ch] : a.by_topic) topics.insert(t);
  for (const auto& [t, ch] : b.by_topic) topics.insert(t);
  for (const std::string& topic : topics) {
    if (tol.topic_ignored(topic)) continue;
    TopicComparison& stats = result.topics[topic];
    const auto ia = a.by_topic.find(topic), ib = b.by_topic.find(topic);
    if (ia == a.by_topic.end() || ib == b.by_topic.end()) {
      const bool in_a = ia != a.by_topic.end();
      const auto msgs = (in_a ? a : b).messages(topic);
      (in_a ? stats.messages_a : stats.messages_b) = msgs.size();
      stats.first = Divergence{topic, msgs.empty() ? 0 : msgs.front().log_time_ns, 0, "(topic)",
                               in_a ? "recorded" : "absent", in_a ? "absent" : "recorded",
                               std::string("the topic is only in ") + (in_a ? "A" : "B")};
      continue;
    }
    const std::vector<Message> ma = a.messages(topic), mb = b.messages(topic);
    stats.messages_a = ma.size();
    stats.messages_b = mb.size();
    const McapSchema* sa = a.schema(ia->second->schema_id);
    const McapSchema* sb = b.schema(ib->second->schema_id);
    if (sa == nullptr || sb == nullptr || sa->name != sb->name) {
      stats.first = Divergence{topic, ma.empty() ? 0 : ma.front().log_time_ns, 0, "(schema)",
                               sa ? sa->name : "none", sb ? sb->name : "none", "the topic's types differ"};
      continue;
    }
    const std::size_t n = std::min(ma.size(), mb.size());
    for (std::size_t i = 0; i < n; ++i) {
      std::optional<Divergence> d;
      const FieldTolerance tt = tol.rule(topic, "log_time_ns");
      const double dt = std::fabs(static_cast<double>(ma[i].log_time_ns) - static_cast<double>(mb[i].log_time_ns));
      if (!tt.ignore && dt > tt.abs + tt.rel * static_cast<double>(std::max(ma[i].log_time_ns, mb[i].log_time_ns))) {
        d = Divergence{topic, 0, 0, "log_time_ns", time_text(ma[i].log_time_ns), time_text(mb[i].log_time_ns),
                       "the messages were recorded at different times"};
      } else {
        try {
          const idl::Value va = idl::decode(a.idl(ma[i].schema_id), sa->name, ma[i].data.data(), ma[i].data.size());
          const idl::Value vb = idl::decode(b.idl(mb[i].schema_id), sb->name, mb[i].data.data(), mb[i].data.size());
          compare_values(va, vb, "", topic, tol, stats, d);
        } catch (const std::exception& e) {
          if (ma[i].data != mb[i].data)
            d = Divergence{topic, 0, 0, "(bytes)", "", "", std::string("cannot decode (") + e.what() + ") and the bytes differ"};
        }
      }
      ++stats.compared;
      if (d) {
        ++stats.diverging;
        if (!stats.first) {
          d->log_time_ns = ma[i].log_time_ns;
          d->index = i;
          stats.first = *d;
        }
      }
    }
    if (ma.size() != mb.size() && (!stats.first || stats.first->log_time_ns > (ma.size() > n ? ma : mb)[n].log_time_ns)) {
      const auto& longer = ma.size() > n ? ma : mb;
      stats.first = Divergence{topic, longer[n].log_time_ns, n, "(message count)", std::to_string(ma.size()),
                               std::to_string(mb.size()),
                               std::string(ma.size() > n ? "A" : "B") + " has more messages from here on"};
    }
  }
  for (const auto& [topic, s] : result.topics) {
    if (!s.first) continue;
    result.equal = false;
    if (!result.first || s.first->log_time_ns < result.first->log_time_ns) result.first = s.first;
  }
  return result;
}

std::string CompareResult::report() const {
  std::ostringstream o;
  if (equal) {
    std::uint64_t n = 0;
    for (const auto& [t, s] : topics) n += s.compared;
    o << "recordings agree: " << topics.size() << " topics, " << n << " messages compared\n";
  } else {
    const Divergence& d = *first;
    o << "first divergence: topic " << d.topic << " at t = " << time_text(d.log_time_ns) << " (message "
      << d.index << "), field " << d.field << ": A " << d.a << " vs B " << d.b << " (" << d.what << ")\n";
  }
  for (const auto& [t, s] : topics) {
    o << "  " << t << ": " << s.messages_a << " / " << s.messages_b << " messages, " << s.compared << " compared, "
      << s.diverging << " diverging, max |difference| " << s.max_abs_difference;
    if (s.first) o << "; first at " << time_text(s.first->log_time_ns) << " in " << s.first->field;
    o << "\n";
  }
  return o.str();
}

}  // namespace ocp
