// What every objrec command-line tool shares: logging to stderr, the config file, parsing of number lists,
// and the mapping of errors to exit codes (so that every tool fails the same way).
//
// Exit codes (objrec::exitCodeFor): 0 ok, 2 invalid input or bad option/usage, 3 not found (file, object, view),
// 4 database (corrupt, locked, read-only, newer schema), 5 i/o, 6 config, 7 timeout, 70 internal error.
#pragma once

#include "objrec/params.hpp"

#include <CLI/CLI.hpp>

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace objrec::cli {

constexpr int kExitUsage = 2;      ///< a command line CLI11 refuses (same code as ErrorCode::InvalidInput)
constexpr int kExitInternal = 70;  ///< an exception that is not an objrec::Error (a bug)

/// The exit-code table above, for --help footers.
std::string exitCodeHelp();

/// Sends all logging (the core's too) to stderr as "<tool>: <level>: <message>", at info level. Call first.
void setupLogging(const std::string& tool);
/// Debug level (-v/--verbose) or the default info level.
void setVerbose(bool verbose);

/// The config in `path` (objrec::loadConfig), or the documented defaults when `path` is empty.
Config loadConfigOrDefaults(const std::string& path);

/// Splits "a,b,c" at commas; empty items are dropped.
std::vector<std::string> splitList(const std::string& text);

/// Parses "a,b,..." into exactly `n` numbers (n = 0: any count >= 1). Throws Error(InvalidInput) naming
/// `option` and the offending item.
std::vector<double> parseNumbers(const std::string& option, const std::string& text, std::size_t n);

/// Parses the command line, then runs `body`, turning every failure into a message on stderr and an exit code:
/// CLI11 parse errors -> its message and kExitUsage (--help -> 0), objrec::Error -> exitCodeFor(code), anything
/// else -> kExitInternal. Returns what `body` returns otherwise.
int run(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

}  // namespace objrec::cli
