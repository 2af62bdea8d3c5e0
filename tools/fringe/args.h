// A strict command-line parser for the fringe subcommands: every option is declared with its
// value's meaning, unit and default (which --help prints), unknown options and malformed
// values are errors (never ignored), and numbers must parse whole and be finite.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "fringe/core/result.h"

namespace fringe::tools {

class ArgParser {
 public:
  ArgParser(std::string command, std::string synopsis, std::string description);

  // A flag with no value.
  void flag(const std::string& name, const std::string& help);
  // An option with a value; `default_text` is shown in --help ("" for none/required).
  void option(const std::string& name, const std::string& value_name, const std::string& help,
              const std::string& default_text = "");
  // Short alias, e.g. alias('o', "output").
  void alias(char short_name, const std::string& name);

  // Parses argv after the subcommand name. --help is reported through helpRequested().
  Status parse(int argc, char** argv);
  bool helpRequested() const { return help_; }
  std::string help() const;

  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;
  const std::vector<std::string>& positionals() const { return positionals_; }
  // Gives an option a value as if it had been typed (defaults that come from a file, such as
  // a recording's settings); checked like typed values when read.
  void set(const std::string& name, const std::string& value) { values_[name] = value; }

  // Typed access with range checks; the error names the option and the accepted range.
  Result<double> getDouble(const std::string& name, double fallback, double lo, double hi) const;
  Result<int> getInt(const std::string& name, int fallback, int lo, int hi) const;
  // One of `choices`.
  Result<std::string> getChoice(const std::string& name, const std::string& fallback,
                                const std::vector<std::string>& choices) const;

 private:
  struct Spec {
    std::string name, value_name, help, default_text;
    bool takes_value;
  };
  const Spec* find(const std::string& name) const;

  std::string command_, synopsis_, description_;
  std::vector<Spec> specs_;
  std::map<char, std::string> aliases_;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positionals_;
  bool help_ = false;
};

// Parses "WxH" (e.g. 1920x1080) with both sides 1..16384.
Result<std::pair<int, int>> parseSize(const std::string& text);

}  // namespace fringe::tools
