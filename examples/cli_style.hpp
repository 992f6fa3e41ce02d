// The example tools' one command-line style, on CLI11 (Debian libcli11-dev): --help on stdout with
// exit 0; a bad command line as "TOOL: message" and a pointer to --help on stderr with exit 2;
// typed values with range checks that reject NaN and infinities; on|off switches. Tool code,
// never included from include/ (the library needs Eigen alone).
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace capstep_examples {

/// Exit code of a bad command line, the same for every tool.
constexpr int kBadCommandLine = 2;

/// A CLI11 application in the shared style: `description` is the tool's synopsis and purpose.
inline void apply_style(CLI::App& app) {
  app.set_help_flag("-h,--help", "print this help on stdout and exit");
  app.get_formatter()->column_width(36);
  app.option_defaults()->always_capture_default();
  // An option given twice: the last value counts (scripts append overrides), as the tools' own
  // parsers did; repeatable options (add_repeatable) keep every value.
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
}

/// Parses the command line. Returns -1 when the tool should go on; otherwise the exit code:
/// 0 after --help (printed on stdout), kBadCommandLine after a bad command line (stderr).
inline int parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e, std::cout, std::cerr);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e, std::cout, std::cerr);
  } catch (const CLI::ParseError& e) {
    std::cerr << app.get_name() << ": " << e.what() << "\n(" << app.get_name()
              << " --help lists the options)\n";
    return kBadCommandLine;
  }
}

/// A finite number within [lo, hi]: unlike CLI::Range, NaN fails.
inline CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v)) return "'" + text + "' is not a number";
        if (!std::isfinite(v)) return "'" + text + "' is not a finite number";
        if (v < lo || v > hi)
          return "'" + text + "' is outside [" + CLI::detail::to_string(lo) + ", " +
                 CLI::detail::to_string(hi) + "]";
        return std::string();
      },
      "FINITE in [" + CLI::detail::to_string(lo) + ", " + CLI::detail::to_string(hi) + "]");
}

/// Any finite number.
inline CLI::Validator finite() { return finite_in(-HUGE_VAL, HUGE_VAL).description("FINITE"); }

/// A number strictly above zero and finite (durations, rates, time constants).
inline CLI::Validator positive() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || !(v > 0))
          return "'" + text + "' is not a positive finite number";
        return std::string();
      },
      "POSITIVE");
}

/// `text` at every `separator`, empty fields kept (CLI::detail::split drops a trailing one).
inline std::vector<std::string> split_fields(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (std::size_t at; (at = text.find(separator, from)) != std::string::npos; from = at + 1)
    out.push_back(text.substr(from, at - from));
  out.push_back(text.substr(from));
  return out;
}

/// `text` as exactly `count` finite numbers joined by `separator` (T:FX:FY:DUR and the like).
inline bool finite_fields(const std::string& text, char separator, std::size_t count, double* out) {
  const std::vector<std::string> fields = split_fields(text, separator);
  if (fields.size() != count) return false;
  for (std::size_t f = 0; f < count; ++f)
    if (!CLI::detail::lexical_cast(fields[f], out[f]) || !std::isfinite(out[f])) return false;
  return true;
}

/// A repeatable `--NAME VALUE` (one VALUE each time, in the order given) into `values`.
inline CLI::Option* add_repeatable(CLI::App& app, const std::string& name, std::vector<std::string>& values,
                                   const std::string& type, const std::string& help) {
  return app.add_option(name, values, help + " (repeatable)")
      ->type_name(type)
      ->default_str("")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

/// `--NAME on|off` into a bool.
inline CLI::Option* add_on_off(CLI::App& app, const std::string& name, bool& value, const std::string& help) {
  return app
      .add_option_function<std::string>(
          name, [&value](const std::string& v) { value = v == "on"; }, help)
      ->check(CLI::IsMember({"on", "off"}))
      ->type_name("on|off")
      ->default_str(value ? "on" : "off");
}

}  // namespace capstep_examples
