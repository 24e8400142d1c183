// Pre-scan of the command line and options files before PetscInitialize (see the header).
#include "wetpack/core/options_prescan.hpp"

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace wetpack {
namespace {

namespace fs = std::filesystem;

constexpr int kMaxIncludeDepth = 32;

struct Scanner {
  std::vector<std::string> stack; ///< canonical paths of the files being read (include chain)
  std::string error;

  bool scan_file(const std::string& name, const std::string& site, bool required);
  bool scan_line(const std::vector<std::string>& tokens, const std::string& where);
  bool scan_arguments(const std::vector<std::string>& args, const std::string& where);
};

std::string canonical_or_plain(const std::string& name) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::path(name), ec);
  return ec ? name : p.string();
}

bool Scanner::scan_file(const std::string& name, const std::string& site, bool required) {
  std::error_code ec;
  if (!fs::exists(name, ec)) {
    if (!required)
      return true;
    error = site + ": cannot open options file " + name + " (no such file)";
    return false;
  }
  if (!fs::is_regular_file(name, ec)) {
    error = site + ": options file " + name + " is not a regular file";
    return false;
  }
  const std::string key = canonical_or_plain(name);
  for (const auto& open : stack)
    if (open == key) {
      error = site + ": options file " + name + " includes itself (an -options_file cycle)";
      return false;
    }
  if (static_cast<int>(stack.size()) >= kMaxIncludeDepth) {
    error = site + ": options files nested deeper than " + std::to_string(kMaxIncludeDepth);
    return false;
  }
  std::ifstream in(name, std::ios::binary);
  if (!in) {
    error = site + ": cannot open options file " + name;
    return false;
  }
  stack.push_back(key);
  std::string line;
  int lineno = 0;
  bool ok = true;
  while (ok && std::getline(in, line)) {
    ++lineno;
    ok = scan_line(split_options_line(line), name + ":" + std::to_string(lineno));
  }
  stack.pop_back();
  return ok;
}

bool Scanner::scan_line(const std::vector<std::string>& t, const std::string& where) {
  if (t.empty())
    return true;
  std::string first = t[0];
  for (auto& c : first)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (first == "alias") {
    if (t.size() != 3 || !is_option_key(t[1]) || !is_option_key(t[2])) {
      error = where + ": an alias line reads 'alias -newname -oldname'";
      return false;
    }
    return true;
  }
  if (!is_option_key(t[0])) {
    error = t[0][0] == '-'
                ? where + ": '" + t[0] + "' is not an option name (-name starts with a letter)"
                : where + ": unexpected '" + t[0] + "' (a line holds one option: -name [value])";
    return false;
  }
  if (t.size() >= 2 && is_option_key(t[1])) {
    error =
        where + ": two options on one line (" + t[0] + " " + t[1] + "); put each on its own line";
    return false;
  }
  if (t.size() > 2) {
    error = where + ": option " + t[0] + " has more than one value ('" + t[2] +
            "'); join a list with commas or quote a value with spaces";
    return false;
  }
  if (t[0] == "-options_file") {
    if (t.size() < 2) {
      error = where + ": option -options_file needs a file name";
      return false;
    }
    return scan_file(t[1], where, true);
  }
  return true;
}

bool Scanner::scan_arguments(const std::vector<std::string>& args, const std::string& where) {
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (args[k] != "-options_file")
      continue;
    if (k + 1 >= args.size() || is_option_key(args[k + 1])) {
      error = "option -options_file needs a file name (" + where + ")";
      return false;
    }
    if (!scan_file(args[k + 1], "option -options_file", true))
      return false;
  }
  return true;
}

} // namespace

bool is_option_key(const std::string& token) {
  if (token.size() < 2 || token[0] != '-')
    return false;
  std::size_t k = token[1] == '-' ? 2 : 1;
  return k < token.size() && std::isalpha(static_cast<unsigned char>(token[k]));
}

std::vector<std::string> split_options_line(const std::string& line) {
  std::string text = line.substr(0, line.find('#'));
  std::vector<std::string> tokens;
  std::string current;
  bool quoted = false, have = false;
  for (char c : text) {
    if (c == '"') {
      quoted = !quoted;
      have = true;
    } else if (!quoted && (c == ' ' || c == '\t' || c == '\r' || c == '\n')) {
      if (have)
        tokens.push_back(current);
      current.clear();
      have = false;
    } else {
      current += c;
      have = true;
    }
  }
  if (have)
    tokens.push_back(current);
  return tokens;
}

std::string prescan_options(int argc, const char* const* argv, const char* env_options) {
  Scanner s;
  std::vector<std::string> args(argv + (argc > 0 ? 1 : 0), argv + argc);
  std::vector<std::string> env;
  if (env_options) {
    std::istringstream in(env_options);
    for (std::string w; in >> w;)
      env.push_back(w);
  }
  bool skip_rc = false;
  for (const auto* list : {&args, &env})
    for (const auto& a : *list)
      skip_rc = skip_rc || a == "-skip_petscrc";
  if (!skip_rc) {
    std::vector<std::string> rc = {".petscrc", "petscrc"};
    if (const char* home = std::getenv("HOME"))
      rc.insert(rc.begin(), std::string(home) + "/.petscrc");
    for (const auto& f : rc)
      if (!s.scan_file(f, f, false))
        return s.error;
  }
  if (!s.scan_arguments(env, "in PETSC_OPTIONS"))
    return s.error;
  if (!s.scan_arguments(args, "on the command line"))
    return s.error;
  return "";
}

} // namespace wetpack
