// The self-contained HTML pages Sieve writes (the classification report, the mission report): one style, one
// escaping, and the script that counts the pictures that decoded, so a headless browser can check a page.
#pragma once

#include <string>

namespace sieve {

std::string htmlEscape(const std::string& text);
// <!DOCTYPE html> up to <body>, with the shared style.
std::string htmlPageStart(const std::string& title);
// Where the page's script writes "N of M pictures shown" once every image has loaded.
std::string htmlImageCheckSpan();
// The script and the closing tags.
std::string htmlPageEnd();

}  // namespace sieve
