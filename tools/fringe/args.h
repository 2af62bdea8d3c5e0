// A strict command-line parser for the fringe subcommands: every option is declared with its
// value's meaning, unit and default (which --help prints), unknown options and malformed
// values are errors (never ignored), and numbers must parse whole and be finite.
#pragma once

#include <cstdint>
#include <functional>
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

  // Options bound to a field, each declared once: the field's value when bound is the default
  // --help shows, parse() (and set()) write the typed value into the field, and a value that
  // does not parse is an error naming the option. Ranges are not here: they belong to the
  // options struct's check(), which reports every problem at once.
  void bind(const std::string& name, int& field, const std::string& value_name,
            const std::string& help);
  void bind(const std::string& name, double& field, const std::string& value_name,
            const std::string& help);
  // The same where the command derives the default after parsing: --help shows `default_text`.
  void bind(const std::string& name, int& field, const std::string& value_name, const std::string& help,
            const std::string& default_text);
  void bind(const std::string& name, double& field, const std::string& value_name, const std::string& help,
            const std::string& default_text);
  void bind(const std::string& name, float& field, const std::string& value_name,
            const std::string& help);
  void bind(const std::string& name, std::size_t& field, const std::string& value_name,
            const std::string& help);
  void bind(const std::string& name, std::string& field, const std::string& value_name,
            const std::string& help);
  // A flag that sets the field to `when_given` (--no-motion-rule: motion_rule = false).
  void bindFlag(const std::string& name, bool& field, const std::string& help,
                bool when_given = true);
  // A quantity typed in other units: the field gets value * scale (--record-segment-mb into
  // bytes). 0 in the field is "off" in the help, and "off" typed leaves 0.
  // One of `choices` (text, value): the help lists them and shows the field's as the default.
  template <typename T>
  void bindChoice(const std::string& name, T& field,
                  std::vector<std::pair<std::string, T>> choices, const std::string& help) {
    std::string names, default_text;
    for (const auto& [text, value] : choices) {
      names += (names.empty() ? "" : "|") + text;
      if (value == field && default_text.empty()) default_text = text;
    }
    bound(name, names, help, default_text,
          [&field, name, choices = std::move(choices)](const std::string& text) {
            std::string list;
            for (const auto& [choice, value] : choices) {
              if (choice == text) {
                field = value;
                return Status::ok();
              }
              list += (list.empty() ? "" : ", ") + choice;
            }
            return invalidArgument("--" + name + " must be one of " + list + ", got '" + text +
                                   "'");
          });
  }
  // Anything else: `assign` turns the typed text into the field (or says why it cannot).
  void bindWith(const std::string& name, const std::string& value_name, const std::string& help,
                const std::string& default_text,
                std::function<Status(const std::string&)> assign) {
    bound(name, value_name, help, default_text, std::move(assign));
  }

  template <typename T>
  void bindScaled(const std::string& name, T& field, double scale, const std::string& value_name,
                  const std::string& help) {
    bindScaledValue(name, double(field) / scale, scale, value_name, help,
                    [&field](double value) { field = T(value); });
  }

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
  Status set(const std::string& name, const std::string& value);

 private:
  struct Spec {
    std::string name, value_name, help, default_text;
    bool takes_value;
    std::function<Status(const std::string&)> assign;  // bound options: writes the field
  };
  void bound(const std::string& name, const std::string& value_name, const std::string& help,
             std::string default_text, std::function<Status(const std::string&)> assign);
  void bindScaledValue(const std::string& name, double shown, double scale,
                       const std::string& value_name, const std::string& help,
                       std::function<void(double)> store);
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
