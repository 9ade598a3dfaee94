// Small text helpers for the pages the toolkit writes.
#pragma once

#include <cstddef>
#include <string>

namespace tk::report {

// Base64 (RFC 4648, with padding) of raw bytes: data URIs and typed arrays in pages.
std::string Base64(const void* data, std::size_t bytes);

// HTML-escapes & < > " '.
std::string HtmlEscape(const std::string& text);

}  // namespace tk::report
