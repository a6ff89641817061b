#pragma once
// Command-line helpers of the core's tools and benchmarks (not part of the library).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <type_traits>

#include "gohome/errors.hpp"
#include "gohome/model.hpp"
#include "gohome/weights.hpp"

namespace gohome::cli {

// The whole of `v` as a base-10 integer within long long; false for "", "12x" or out of range.
inline bool parse_integer(const std::string& v, long long& out) {
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(v.c_str(), &end, 10);
  return !v.empty() && *end == '\0' && errno != ERANGE;
}

// Walks argv as "--flag value" pairs. Numbers are parsed strictly: "12x", "", or a value out of
// range end the program with status 2 and a message, instead of silently becoming 0.
class Args {
 public:
  Args(const char* program, int argc, char** argv) : program_(program), argc_(argc), argv_(argv) {}

  // Moves to the next flag; false after the last one.
  bool next() {
    if (++i_ >= argc_) return false;
    flag_ = argv_[i_];
    return true;
  }
  const std::string& flag() const { return flag_; }
  bool help() const { return flag_ == "--help" || flag_ == "-h"; }

  std::string value() {
    if (i_ + 1 >= argc_) fail(flag_ + " needs a value");
    return argv_[++i_];
  }
  double number() {
    const std::string v = value();
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || errno == ERANGE) fail(flag_ + " expects a number, got '" + v + "'");
    return x;
  }
  long long integer(long long min, long long max) {
    const std::string v = value();
    long long x = 0;
    if (!parse_integer(v, x)) fail(flag_ + " expects an integer, got '" + v + "'");
    if (x < min || x > max)
      fail(flag_ + " must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + v);
    return x;
  }
  [[noreturn]] void fail(const std::string& message) const {
    std::fprintf(stderr, "%s: %s (see --help)\n", program_, message.c_str());
    std::exit(2);
  }
  [[noreturn]] void unknown() const { fail("unknown argument '" + flag_ + "'"); }

 private:
  const char* program_;
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string flag_;
};

// A weights file with the default ModelConfig and random weights in the temp folder, for runs
// without --weights; the caller removes it once loaded.
inline std::string write_random_weights(const std::string& stem, unsigned seed) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            (stem + "_" + std::to_string(::getpid()) + ".safetensors")).string();
  const ModelConfig cfg;
  WeightsFile::save(path, cfg, Model::random_tensors(cfg, seed));
  return path;
}

// The body of a tool's main, with the library's errors as an exit status and one line on stderr:
// an InputError (a bad option value or input) is a usage error, 2, the status Args gives; any
// other gohome::Error (a file that cannot be read, corrupt weights) is 1. `body` returns the
// status, or nothing for 0.
template <typename Body>
int run_main(const char* program, Body&& body) {
  try {
    if constexpr (std::is_void_v<decltype(body())>) {
      body();
      return 0;
    } else {
      return body();
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "%s: %s\n", program, e.what());
    return 1;
  }
}

}  // namespace gohome::cli
