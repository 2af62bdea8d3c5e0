// Strict option parsing for the fringe command line.
#include "args.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>
#include <type_traits>

namespace fringe::tools {

ArgParser::ArgParser(std::string command, std::string synopsis, std::string description)
    : command_(std::move(command)), synopsis_(std::move(synopsis)),
      description_(std::move(description)) {}

void ArgParser::flag(const std::string& name, const std::string& help) {
  specs_.push_back({name, "", help, "", false, {}});
}

void ArgParser::option(const std::string& name, const std::string& value_name,
                       const std::string& help, const std::string& default_text) {
  specs_.push_back({name, value_name, help, default_text, true, {}});
}

void ArgParser::bound(const std::string& name, const std::string& value_name,
                      const std::string& help, std::string default_text,
                      std::function<Status(const std::string&)> assign) {
  specs_.push_back({name, value_name, help, std::move(default_text), !value_name.empty(),
                    std::move(assign)});
}

namespace {

// A whole, finite number of type T from all of `text`, or nullopt.
template <typename T>
std::optional<T> parseWhole(const std::string& text) {
  T value{};
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, value);
  if (text.empty() || r.ec != std::errc() || r.ptr != end) return std::nullopt;
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(value)) return std::nullopt;
  }
  return value;
}

std::string numberText(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

}  // namespace

void ArgParser::bind(const std::string& name, int& field, const std::string& value_name,
                     const std::string& help) {
  bind(name, field, value_name, help, std::to_string(field));
}

void ArgParser::bind(const std::string& name, double& field, const std::string& value_name,
                     const std::string& help) {
  bind(name, field, value_name, help, numberText(field));
}

void ArgParser::bind(const std::string& name, int& field, const std::string& value_name,
                     const std::string& help, const std::string& default_text) {
  bound(name, value_name, help, default_text, [&field, name](const std::string& text) {
    const auto v = parseWhole<int>(text);
    if (!v) return invalidArgument("--" + name + " must be a whole number, got '" + text + "'");
    field = *v;
    return Status::ok();
  });
}

void ArgParser::bind(const std::string& name, double& field, const std::string& value_name,
                     const std::string& help, const std::string& default_text) {
  bound(name, value_name, help, default_text, [&field, name](const std::string& text) {
    const auto v = parseWhole<double>(text);
    if (!v) return invalidArgument("--" + name + " must be a number, got '" + text + "'");
    field = *v;
    return Status::ok();
  });
}

void ArgParser::bind(const std::string& name, float& field, const std::string& value_name,
                     const std::string& help) {
  bound(name, value_name, help, numberText(field), [&field, name](const std::string& text) {
    const auto v = parseWhole<double>(text);
    if (!v) return invalidArgument("--" + name + " must be a number, got '" + text + "'");
    field = float(*v);
    return Status::ok();
  });
}

void ArgParser::bind(const std::string& name, std::size_t& field, const std::string& value_name,
                     const std::string& help) {
  bound(name, value_name, help, std::to_string(field), [&field, name](const std::string& text) {
    const auto v = parseWhole<std::size_t>(text);
    if (!v) return invalidArgument("--" + name + " must be a whole number, got '" + text + "'");
    field = *v;
    return Status::ok();
  });
}

void ArgParser::bind(const std::string& name, std::string& field, const std::string& value_name,
                     const std::string& help) {
  bound(name, value_name, help, field, [&field](const std::string& text) {
    field = text;
    return Status::ok();
  });
}

void ArgParser::bindFlag(const std::string& name, bool& field, const std::string& help,
                         bool when_given) {
  bound(name, "", help, "", [&field, when_given](const std::string&) {
    field = when_given;
    return Status::ok();
  });
}

void ArgParser::bindScaledValue(const std::string& name, double shown, double scale,
                                const std::string& value_name, const std::string& help,
                                std::function<void(double)> store) {
  bound(name, value_name, help, shown == 0 ? std::string("off") : numberText(shown),
        [name, scale, store = std::move(store)](const std::string& text) {
          if (text == "off") {
            store(0.0);
            return Status::ok();
          }
          const auto v = parseWhole<double>(text);
          if (!v || *v < 0) {
            return invalidArgument("--" + name + " must be a number >= 0 (or off), got '" + text +
                                   "'");
          }
          store(*v * scale);
          return Status::ok();
        });
}

Status ArgParser::set(const std::string& name, const std::string& value) {
  values_[name] = value;
  const Spec* spec = find(name);
  return spec && spec->assign ? spec->assign(value) : Status::ok();
}

void ArgParser::alias(char short_name, const std::string& name) { aliases_[short_name] = name; }

const ArgParser::Spec* ArgParser::find(const std::string& name) const {
  for (const Spec& s : specs_) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

Status ArgParser::parse(int argc, char** argv) {
  bool options_done = false;
  for (int i = 0; i < argc; ++i) {
    std::string arg = argv[i];
    if (options_done || arg.size() < 2 || arg[0] != '-' || arg == "-") {
      positionals_.push_back(arg);
      continue;
    }
    if (arg == "--") {
      options_done = true;
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      continue;
    }
    std::string name;
    std::optional<std::string> inline_value;
    if (arg[1] == '-') {
      name = arg.substr(2);
      const auto eq = name.find('=');
      if (eq != std::string::npos) {
        inline_value = name.substr(eq + 1);
        name = name.substr(0, eq);
      }
    } else {
      if (arg.size() != 2 || !aliases_.count(arg[1])) {
        // A negative number given as a positional is not an option.
        double unused;
        const auto r = std::from_chars(arg.data(), arg.data() + arg.size(), unused);
        if (r.ec == std::errc() && r.ptr == arg.data() + arg.size()) {
          positionals_.push_back(arg);
          continue;
        }
        return invalidArgument("unknown option '" + arg + "'");
      }
      name = aliases_.at(arg[1]);
    }
    const Spec* spec = find(name);
    if (!spec) return invalidArgument("unknown option '--" + name + "'");
    if (!spec->takes_value) {
      if (inline_value) return invalidArgument("option --" + name + " takes no value");
      FRINGE_RETURN_IF_ERROR(set(name, "1"));
      continue;
    }
    if (inline_value) {
      FRINGE_RETURN_IF_ERROR(set(name, *inline_value));
    } else {
      if (i + 1 >= argc) return invalidArgument("option --" + name + " needs a value (" + spec->value_name + ")");
      FRINGE_RETURN_IF_ERROR(set(name, argv[++i]));
    }
  }
  return Status::ok();
}

std::optional<std::string> ArgParser::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

namespace {

constexpr std::size_t kHelpIndent = 30, kHelpWidth = 100;

// A line break in a help text is kept where the next line starts a labelled case
// ("software: ..."); elsewhere it is the author's wrap for an old width, and the text reflows.
std::string softenLineBreaks(const std::string& text) {
  std::string out = text;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i] != '\n') continue;
    std::size_t j = i + 1;
    while (j < out.size() && (std::isalnum(static_cast<unsigned char>(out[j])) || out[j] == '-' ||
                              out[j] == '_' || out[j] == '+'))
      ++j;
    const bool labelled = j > i + 1 && j < out.size() && out[j] == ':';
    if (!labelled) out[i] = ' ';
  }
  return out;
}

// `text` broken into lines of at most `width - indent` characters at spaces (a longer word
// stays whole), each line after the first indented by `indent`; '\n' in `text` always breaks.
std::string wrapHelp(const std::string& raw, std::size_t indent, std::size_t width) {
  const std::string text = softenLineBreaks(raw);
  const std::size_t room = width - indent;
  std::string out;
  std::size_t line_start = 0;
  while (line_start <= text.size()) {
    std::size_t line_end = text.find('\n', line_start);
    if (line_end == std::string::npos) line_end = text.size();
    std::size_t at = line_start;
    do {
      std::size_t cut = line_end;
      if (line_end - at > room) {
        const std::size_t space = text.rfind(' ', at + room);
        cut = space != std::string::npos && space > at ? space : text.find(' ', at + room);
        if (cut == std::string::npos || cut > line_end) cut = line_end;
      }
      if (!out.empty()) out += "\n" + std::string(indent, ' ');
      out += text.substr(at, cut - at);
      at = cut < line_end ? cut + 1 : line_end;
    } while (at < line_end);
    line_start = line_end + 1;
  }
  return out;
}

}  // namespace

std::string ArgParser::help() const {
  std::ostringstream out;
  out << "Usage: fringe " << command_ << " " << synopsis_ << "\n\n" << description_ << "\n\nOptions:\n";
  for (const Spec& s : specs_) {
    std::string left = "  ";
    for (const auto& [c, n] : aliases_) {
      if (n == s.name) left += std::string("-") + c + ", ";
    }
    left += "--" + s.name;
    if (s.takes_value) left += " " + s.value_name;
    out << left;
    if (left.size() < 30) {
      out << std::string(30 - left.size(), ' ');
    } else {
      out << "\n" << std::string(30, ' ');
    }
    // Wrapped at kHelpWidth; continuation lines (the text's own line breaks and the wraps)
    // start under its first line, not at column 0.
    std::string text = s.help;
    if (!s.default_text.empty()) text += " [default: " + s.default_text + "]";
    out << wrapHelp(text, kHelpIndent, kHelpWidth) << "\n";
  }
  out << "  -h, --help                  show this help\n";
  return out.str();
}

Result<std::pair<int, int>> parseSize(const std::string& text) {
  const auto x = text.find('x');
  if (x == std::string::npos) return invalidArgument("size must be WIDTHxHEIGHT, got '" + text + "'");
  int w = 0, h = 0;
  const char* b = text.data();
  const auto r1 = std::from_chars(b, b + x, w);
  const auto r2 = std::from_chars(b + x + 1, b + text.size(), h);
  if (r1.ec != std::errc() || r1.ptr != b + x || r2.ec != std::errc() || r2.ptr != b + text.size() ||
      w < 1 || h < 1 || w > 16384 || h > 16384) {
    return invalidArgument("size must be WIDTHxHEIGHT with sides 1..16384, got '" + text + "'");
  }
  return std::make_pair(w, h);
}

}  // namespace fringe::tools
