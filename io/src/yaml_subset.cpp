// See yaml_subset.h.
#include "yaml_subset.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace fringe::io::yaml {
namespace {

constexpr int kMaxDepth = 64;

struct Line {
  int number = 0;  // 1-based, for messages
  int indent = 0;
  std::string content;  // without indentation, comment and trailing blanks
};

Status error(int line, const std::string& what) {
  return badInput("line " + std::to_string(line) + ": " + what);
}

// Splits the text into meaningful lines: comments (a # at the start or after a blank,
// outside quotes) and blank lines removed.
Result<std::vector<Line>> splitLines(const std::string& text) {
  std::vector<Line> lines;
  std::size_t at = 0;
  int number = 0;
  while (at <= text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string raw = text.substr(at, end - at);
    at = end + 1;
    ++number;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    Line line;
    line.number = number;
    std::size_t i = 0;
    while (i < raw.size() && raw[i] == ' ') ++i;
    if (i < raw.size() && raw[i] == '\t') return error(number, "a tab in the indentation");
    line.indent = int(i);
    char quote = 0;
    std::size_t stop = raw.size();
    for (std::size_t k = i; k < raw.size(); ++k) {
      const char c = raw[k];
      if (static_cast<unsigned char>(c) < 0x20 && c != '\t')
        return error(number, "a control character");
      if (quote) {
        if (c == '\\' && quote == '"')
          ++k;
        else if (c == quote)
          quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (k == i || raw[k - 1] == ' ' || raw[k - 1] == '\t')) {
        stop = k;
        break;
      }
    }
    std::string content = raw.substr(i, stop - i);
    while (!content.empty() && (content.back() == ' ' || content.back() == '\t'))
      content.pop_back();
    if (content.empty()) continue;
    line.content = std::move(content);
    lines.push_back(std::move(line));
    if (end == text.size()) break;
  }
  return lines;
}

// A quoted or plain scalar that must fill `s` entirely.
Status parseScalar(const std::string& s, int line, Node& out) {
  out.kind = Node::Kind::kScalar;
  if (s.empty()) {
    out.kind = Node::Kind::kNull;
    return Status::ok();
  }
  if (s[0] == '"' || s[0] == '\'') {
    const char q = s[0];
    std::string value;
    std::size_t k = 1;
    for (; k < s.size(); ++k) {
      if (s[k] == q) break;
      if (q == '"' && s[k] == '\\' && k + 1 < s.size()) {
        const char e = s[++k];
        value += e == 'n' ? '\n' : e == 't' ? '\t' : e;
      } else {
        value += s[k];
      }
    }
    if (k >= s.size()) return error(line, "an unterminated quoted string");
    if (k + 1 != s.size()) return error(line, "text after a quoted string");
    out.text = std::move(value);
    out.quoted = true;
    return Status::ok();
  }
  for (const char c : s) {
    if (c == '[' || c == ']' || c == '{' || c == '}')
      return error(line, "a bracket inside the plain value '" + s + "'");
  }
  out.text = s;
  return Status::ok();
}

// Flow collections: [a, b] and {k: v}, nested, across the gathered text.
class FlowParser {
 public:
  FlowParser(const std::string& s, int line) : s_(s), line_(line) {}
  Status parse(Node& out) {
    FRINGE_RETURN_IF_ERROR(value(out, 0));
    skipBlanks();
    if (at_ != s_.size()) return error(line_, "text after the closing bracket");
    return Status::ok();
  }

 private:
  void skipBlanks() {
    while (at_ < s_.size() && (s_[at_] == ' ' || s_[at_] == '\t' || s_[at_] == '\n')) ++at_;
  }
  Status value(Node& out, int depth) {
    if (depth > kMaxDepth) return error(line_, "nested too deeply");
    skipBlanks();
    if (at_ < s_.size() && s_[at_] == '!') {
      const std::size_t end = s_.find_first_of(" ,]}", at_);
      out.tag = s_.substr(at_, end - at_);
      if (out.tag.rfind("!!", 0) == 0) out.tag.erase(0, 2);
      at_ = end == std::string::npos ? s_.size() : end;
      skipBlanks();
    }
    if (at_ >= s_.size()) return error(line_, "a value is missing");
    if (s_[at_] == '[') return sequence(out, depth);
    if (s_[at_] == '{') return map(out, depth);
    return scalar(out);
  }
  Status scalar(Node& out) {
    const std::size_t begin = at_;
    if (s_[at_] == '"' || s_[at_] == '\'') {
      const char q = s_[at_++];
      while (at_ < s_.size() && s_[at_] != q) at_ += (q == '"' && s_[at_] == '\\') ? 2 : 1;
      if (at_ >= s_.size()) return error(line_, "an unterminated quoted string");
      ++at_;
    } else {
      while (at_ < s_.size() && s_[at_] != ',' && s_[at_] != ']' && s_[at_] != '}' &&
             s_[at_] != ':' && s_[at_] != '\n')
        ++at_;
    }
    std::string text = s_.substr(begin, at_ - begin);
    while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.pop_back();
    return parseScalar(text, line_, out);
  }
  Status sequence(Node& out, int depth) {
    ++at_;  // [
    out.kind = Node::Kind::kSequence;
    skipBlanks();
    if (at_ < s_.size() && s_[at_] == ']') {
      ++at_;
      return Status::ok();
    }
    for (;;) {
      Node item;
      FRINGE_RETURN_IF_ERROR(value(item, depth + 1));
      if (item.kind == Node::Kind::kNull) return error(line_, "an empty item in a [ ] list");
      out.items.push_back(std::move(item));
      skipBlanks();
      if (at_ >= s_.size()) return error(line_, "a [ ] list that is never closed");
      if (s_[at_] == ']') {
        ++at_;
        return Status::ok();
      }
      if (s_[at_] != ',') return error(line_, "expected , or ] in a [ ] list");
      ++at_;
    }
  }
  Status map(Node& out, int depth) {
    ++at_;  // {
    out.kind = Node::Kind::kMap;
    skipBlanks();
    if (at_ < s_.size() && s_[at_] == '}') {
      ++at_;
      return Status::ok();
    }
    for (;;) {
      Node key;
      skipBlanks();
      if (at_ >= s_.size()) return error(line_, "a { } map that is never closed");
      FRINGE_RETURN_IF_ERROR(scalar(key));
      skipBlanks();
      if (at_ >= s_.size() || s_[at_] != ':')
        return error(line_, "expected key: value in a { } map");
      ++at_;
      Node v;
      FRINGE_RETURN_IF_ERROR(value(v, depth + 1));
      out.entries.push_back({key.text, std::move(v)});
      skipBlanks();
      if (at_ >= s_.size()) return error(line_, "a { } map that is never closed");
      if (s_[at_] == '}') {
        ++at_;
        return Status::ok();
      }
      if (s_[at_] != ',') return error(line_, "expected , or } in a { } map");
      ++at_;
    }
  }

  const std::string& s_;
  int line_;
  std::size_t at_ = 0;
};

bool isItem(const std::string& content) {
  return content[0] == '-' && (content.size() == 1 || content[1] == ' ');
}

class BlockParser {
 public:
  explicit BlockParser(std::vector<Line> lines) : lines_(std::move(lines)) {}

  Result<Node> document() {
    Node root;
    if (pos_ < lines_.size()) {
      FRINGE_RETURN_IF_ERROR(block(lines_[pos_].indent, root, 0));
    }
    if (pos_ < lines_.size()) return error(lines_[pos_].number, "unexpected indentation");
    return root;
  }

 private:
  Status block(int indent, Node& out, int depth) {
    if (depth > kMaxDepth) return error(lines_[pos_].number, "nested too deeply");
    return isItem(lines_[pos_].content) ? sequence(indent, out, depth) : map(indent, out, depth);
  }

  Status map(int indent, Node& out, int depth) {
    out.kind = Node::Kind::kMap;
    while (pos_ < lines_.size() && lines_[pos_].indent == indent) {
      const Line& line = lines_[pos_];
      if (isItem(line.content)) return error(line.number, "a '- ' item among key: value lines");
      // The key ends at the first ':' followed by a blank or the end of the line.
      std::size_t colon = std::string::npos;
      char quote = 0;
      for (std::size_t k = 0; k < line.content.size(); ++k) {
        const char c = line.content[k];
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == ':' && (k + 1 == line.content.size() || line.content[k + 1] == ' ')) {
          colon = k;
          break;
        }
      }
      if (colon == std::string::npos || colon == 0)
        return error(line.number, "expected key: value");
      Node key;
      std::string key_text = line.content.substr(0, colon);
      while (!key_text.empty() && key_text.back() == ' ') key_text.pop_back();
      FRINGE_RETURN_IF_ERROR(parseScalar(key_text, line.number, key));
      if (out.get(key.text)) return error(line.number, "the key '" + key.text + "' appears twice");
      std::string rest = colon + 1 < line.content.size() ? line.content.substr(colon + 2) : "";
      ++pos_;
      Node v;
      FRINGE_RETURN_IF_ERROR(value(rest, indent, line.number, v, depth, true));
      out.entries.push_back({key.text, std::move(v)});
    }
    return Status::ok();
  }

  // `under_key`: the items sit at their key's own indentation ("key:\n- a"), so the next
  // key: value line at that indentation ends the list instead of being an error.
  Status sequence(int indent, Node& out, int depth, bool under_key = false) {
    out.kind = Node::Kind::kSequence;
    while (pos_ < lines_.size() && lines_[pos_].indent == indent && isItem(lines_[pos_].content)) {
      const Line& line = lines_[pos_];
      std::string rest = line.content.size() > 2 ? line.content.substr(2) : "";
      while (!rest.empty() && rest.front() == ' ') rest.erase(0, 1);
      ++pos_;
      Node v;
      FRINGE_RETURN_IF_ERROR(value(rest, indent, line.number, v, depth, false));
      out.items.push_back(std::move(v));
    }
    if (!under_key && pos_ < lines_.size() && lines_[pos_].indent == indent)
      return error(lines_[pos_].number, "a key: value line among '- ' items");
    return Status::ok();
  }

  // The value after "key:" or "- " on line `number` (rest of the line), or the block below.
  Status value(std::string rest, int indent, int number, Node& out, int depth, bool in_map) {
    if (!rest.empty() && rest[0] == '!') {
      const std::size_t end = rest.find(' ');
      out.tag = rest.substr(0, end);
      if (out.tag.rfind("!!", 0) == 0) out.tag.erase(0, 2);
      rest = end == std::string::npos ? "" : rest.substr(end + 1);
      while (!rest.empty() && rest.front() == ' ') rest.erase(0, 1);
    }
    if (rest.empty()) {
      if (pos_ < lines_.size() && lines_[pos_].indent > indent)
        return block(lines_[pos_].indent, out, depth + 1);
      // "key:" followed by "- " items at the key's own indentation, as YAML allows.
      if (in_map && pos_ < lines_.size() && lines_[pos_].indent == indent &&
          isItem(lines_[pos_].content))
        return sequence(indent, out, depth + 1, true);
      out.kind = Node::Kind::kNull;
      return Status::ok();
    }
    if (rest[0] == '[' || rest[0] == '{') {
      // A flow collection may continue on more-indented lines until its brackets close.
      std::string flow = rest;
      while (!balanced(flow)) {
        if (pos_ >= lines_.size() || lines_[pos_].indent <= indent)
          return error(number, "a [ ] or { } that is never closed");
        flow += "\n" + lines_[pos_].content;
        ++pos_;
      }
      Node tagged = out;
      FlowParser parser(flow, number);
      FRINGE_RETURN_IF_ERROR(parser.parse(out));
      if (!tagged.tag.empty()) out.tag = tagged.tag;
      return Status::ok();
    }
    return parseScalar(rest, number, out);
  }

  static bool balanced(const std::string& s) {
    int depth = 0;
    char quote = 0;
    for (std::size_t k = 0; k < s.size(); ++k) {
      const char c = s[k];
      if (quote) {
        if (c == '\\' && quote == '"')
          ++k;
        else if (c == quote)
          quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if (c == ']' || c == '}') {
        if (--depth <= 0) return true;  // closed (text after it is the flow parser's to refuse)
      }
    }
    return depth <= 0 && quote == 0;
  }

  std::vector<Line> lines_;
  std::size_t pos_ = 0;
};

}  // namespace

const Node* Node::get(const std::string& key) const {
  for (const Entry& e : entries) {
    if (e.key == key) return &e.value;
  }
  return nullptr;
}

bool Node::number(double* out) const {
  if (kind != Kind::kScalar || quoted || text.empty()) return false;
  std::string t = text;
  const bool negative = t[0] == '-';
  if (t[0] == '-' || t[0] == '+') t.erase(0, 1);
  if (t == ".nan" || t == ".NaN" || t == ".Nan" || t == ".NAN") {
    *out = std::nan("");
    return true;
  }
  if (t == ".inf" || t == ".Inf" || t == ".INF") {
    *out = negative ? -HUGE_VAL : HUGE_VAL;
    return true;
  }
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE) return false;
  for (const char c : text) {  // strtod also takes "nan", "inf" and hex: not YAML numbers here
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+' ||
          c == 'e' || c == 'E'))
      return false;
  }
  *out = v;
  return true;
}

bool Node::integer(long* out) const {
  if (kind != Kind::kScalar || quoted || text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + text.size() || errno == ERANGE) return false;
  *out = v;
  return true;
}

Result<Node> parse(const std::string& text) {
  auto lines = splitLines(text);
  if (!lines) return lines.status();
  std::vector<Line>& l = *lines;
  std::size_t first = 0;
  if (!l.empty() && l[0].indent == 0 && l[0].content[0] == '%') {
    const std::string& d = l[0].content;
    if (!(d.rfind("%YAML:1.", 0) == 0 || d.rfind("%YAML 1.", 0) == 0) || d.size() != 9 ||
        !std::isdigit(static_cast<unsigned char>(d[8])))
      return error(l[0].number, "expected %YAML:1.0, got '" + d + "'");
    ++first;
  }
  if (first < l.size() && l[first].indent == 0 && l[first].content.rfind("---", 0) == 0) {
    if (l[first].content != "---") return error(l[first].number, "text after the --- marker");
    ++first;
  }
  for (std::size_t k = first; k < l.size(); ++k) {
    const std::string& c = l[k].content;
    if (l[k].indent == 0 && (c[0] == '%' || c.rfind("---", 0) == 0 || c.rfind("...", 0) == 0))
      return error(l[k].number, "only one YAML document is read");
  }
  l.erase(l.begin(), l.begin() + std::ptrdiff_t(first));
  return BlockParser(std::move(l)).document();
}

}  // namespace fringe::io::yaml
