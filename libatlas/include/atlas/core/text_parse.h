#pragma once
/// Small text-parsing helpers shared by the file readers (no locale, exact round trips).
#include <string>
#include <string_view>
#include <vector>

namespace atlas::text {

/// s without leading and trailing whitespace (spaces, tabs, CR, LF).
std::string_view trim(std::string_view s);
/// Whitespace-separated tokens of s.
std::vector<std::string_view> split_ws(std::string_view s);
/// Whole-token parses (a leading '+' is accepted); false when the token is not exactly a number.
bool parse_double(std::string_view tok, double& out);
bool parse_int(std::string_view tok, long long& out);
/// A token as an error message shows it: in single quotes, its first 20 characters, unprintable
/// bytes as '?', "..." when it is longer (a 100,000-character or binary token stays one short line).
std::string quoted(std::string_view tok);

}  // namespace atlas::text
