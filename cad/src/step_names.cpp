// SPDX-License-Identifier: GPL-2.0-or-later
// A one-pass lexer of ISO 10303-21 just deep enough to find the entity instance names: strings
// ('...', '' inside), comments (/* ... */), lists, statement ends and "#digits". Written by hand:
// no Debian library parses Part 21 short of OpenCascade itself, whose slow path it guards.
#include "step_names.h"

#include <algorithm>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "vsfix/core/error.h"

namespace vsfix::cad::internal {
namespace {

constexpr std::uint64_t kMaxName = 2147483647;  // INT32_MAX: what atoi returns unharmed

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

/// Whether a quote before text[from] closes a string for OpenCascade's lexer (StepFile/step.lex:
/// the quote followed by [" "\n\r]* and ',' or ')': in that flex class the double quote is a
/// character of its own, skipped like the blank).
bool ClosesString(std::string_view text, std::size_t from) {
  for (std::size_t k = from; k < text.size(); ++k) {
    const char c = text[k];
    if (c == ',' || c == ')') return true;
    if (c != ' ' && c != '"' && c != '\n' && c != '\r') return false;
  }
  return false;
}

/// Whether text[i] starts OpenCascade's end keyword "END-ISO[0-9-]*;", after which its lexer
/// skips everything. Only as a token of its own (not inside a
/// name such as XEND-ISO, which OpenCascade reads as XEND, -, ISO and goes on), and in capitals
/// only: whether OpenCascade's lexer folds case differs between its versions, and reading on
/// where it stops errs on the safe side.
bool EndKeyword(std::string_view text, std::size_t i) {
  constexpr std::string_view kEnd = "END-ISO";
  if (text.substr(i, kEnd.size()) != kEnd) return false;
  if (i > 0) {
    const char b = text[i - 1];
    if ((b >= 'A' && b <= 'Z') || (b >= 'a' && b <= 'z') || IsDigit(b) || b == '_' || b == '!') {
      return false;
    }
  }
  std::size_t k = i + kEnd.size();
  while (k < text.size() && (IsDigit(text[k]) || text[k] == '-')) ++k;
  return k < text.size() && text[k] == ';';
}

struct Reference {
  std::uint32_t name;
  int line;
};

}  // namespace

void CheckStepInstanceNames(std::string_view text, const std::string& file) {
  auto fail = [&](int line, const std::string& what) {
    throw core::InputError(file + ": line " + std::to_string(line) + ": " + what +
                           "; not a usable STEP file");
  };
  std::unordered_map<std::uint32_t, int> defined;  // name -> line of its definition
  std::vector<Reference> references;
  int line = 1;
  int depth = 0;
  int open_line = 0;  // where the outermost open '(' is
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == '\'') {
      const int start = line;
      ++i;
      while (true) {
        if (i >= n) fail(start, "a string opened here is not closed");
        if (text[i] == '\n') ++line;
        // OpenCascade's rule, not the standard's (which reads '' as a quote inside): a quote
        // ends the string only when blanks and line ends, then ',' or ')', follow it. Where the
        // two differ ('x'') or 'it's'), OpenCascade's is the one that decides what it reads.
        if (text[i] == '\'' && ClosesString(text, i + 1)) {
          ++i;
          break;
        }
        ++i;
      }
    } else if (c == '/' && i + 1 < n && text[i + 1] == '*') {
      const int start = line;
      i += 2;
      while (true) {
        if (i + 1 >= n) fail(start, "a comment opened here is not closed");
        if (text[i] == '*' && text[i + 1] == '/') {
          i += 2;
          break;
        }
        if (text[i] == '\n') ++line;
        ++i;
      }
    } else if (c == 'E' && EndKeyword(text, i)) {
      break;  // OpenCascade reads nothing after the end of the exchange structure
    } else if (c == '(') {
      if (depth == 0) open_line = line;
      if (++depth > kMaxStepListDepth) {
        fail(line, "lists nested deeper than " + std::to_string(kMaxStepListDepth) + " levels");
      }
      ++i;
    } else if (c == ')') {
      if (--depth < 0) fail(line, "')' closes no '('");
      ++i;
    } else if (c == ';') {
      if (depth != 0) {
        fail(line, "the statement ends with the '(' of line " + std::to_string(open_line) +
                       " still open");
      }
      ++i;
    } else if (c == '#' && i + 1 < n && IsDigit(text[i + 1])) {
      std::size_t j = i + 1;
      std::uint64_t name = 0;
      bool too_large = false;
      for (; j < n && IsDigit(text[j]); ++j) {
        name = name * 10 + static_cast<std::uint64_t>(text[j] - '0');
        if (name > kMaxName) {
          too_large = true;
          name = kMaxName + 1;  // stays too large, never wraps
        }
      }
      if (name == 0 || too_large) {
        const std::string_view written = text.substr(i, std::min<std::size_t>(j - i, 24));
        fail(line, "entity instance name " + std::string(written) + (j - i > 24 ? "..." : "") +
                       " is not in 1 .. 2147483647");
      }
      // The name is defined when '=' follows it at statement level, with only blanks and tabs
      // between (OpenCascade's rule: on another line it is a reference).
      std::size_t k = j;
      while (k < n && (text[k] == ' ' || text[k] == '\t')) ++k;
      const auto id = static_cast<std::uint32_t>(name);
      if (depth == 0 && k < n && text[k] == '=') {
        const auto [it, inserted] = defined.emplace(id, line);
        if (!inserted) {
          std::string what = "entity #";
          what += std::to_string(id) + " is defined again (first at line ";
          what += std::to_string(it->second) + ")";
          fail(line, what);
        }
      } else {
        references.push_back({id, line});
      }
      i = k;
    } else {
      ++i;
    }
  }
  for (const Reference& r : references) {
    if (!defined.contains(r.name)) {
      std::string what = "#";
      what += std::to_string(r.name);
      what += " is referenced but never defined";
      fail(r.line, what);
    }
  }
}

}  // namespace vsfix::cad::internal
