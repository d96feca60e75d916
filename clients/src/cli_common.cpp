#include "cli_common.hpp"

#include "objrec/config.hpp"
#include "objrec/error.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <new>
#include <sstream>

namespace objrec::cli {

std::string exitCodeHelp() {
  return "Exit codes: 0 ok, 2 invalid input or usage, 3 not found, 4 database error, 5 i/o error, 6 config error, "
         "7 timeout, 70 internal error.";
}

void setupLogging(const std::string& tool) {
  // stdout carries results (JSON, CSV, tables); every log line, the core's warnings included, goes to stderr.
  auto logger = spdlog::stderr_color_mt(tool);
  logger->set_pattern("%n: %^%l%$: %v");
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::info);
}

void setVerbose(bool verbose) { spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info); }

Config loadConfigOrDefaults(const std::string& path) {
  if (path.empty()) return Config{};
  return loadConfig(path);
}

std::vector<std::string> splitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto b = item.find_first_not_of(" \t");
    const auto e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

std::vector<double> parseNumbers(const std::string& option, const std::string& text, std::size_t n) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double x = std::stod(item, &used);
      if (item.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(item);
      if (!std::isfinite(x)) throw std::invalid_argument(item);
      v.push_back(x);
    } catch (const std::exception&) {
      throw Error(ErrorCode::InvalidInput, option + " '" + text + "': '" + item + "' is not a finite number");
    }
  }
  if (n > 0 && v.size() != n)
    throw Error(ErrorCode::InvalidInput, option + " '" + text + "': expected " + std::to_string(n) +
                                             " comma-separated numbers, got " + std::to_string(v.size()));
  if (n == 0 && v.empty()) throw Error(ErrorCode::InvalidInput, option + ": expected at least one number");
  return v;
}

int run(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  try {
    try {
      app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
      const int rc = app.exit(e);  // prints help, or the message and a usage hint
      return rc == 0 ? 0 : kExitUsage;
    }
    return body();
  } catch (const Error& e) {
    spdlog::error("{}", e.what());
    return exitCodeFor(e.code());
  } catch (const std::bad_alloc&) {
    spdlog::error("out of memory");
    return kExitInternal;
  } catch (const std::exception& e) {
    spdlog::error("unexpected error (a bug, please report it): {}", e.what());
    return kExitInternal;
  } catch (...) {
    spdlog::error("unexpected error of unknown type (a bug, please report it)");
    return kExitInternal;
  }
}

}  // namespace objrec::cli
