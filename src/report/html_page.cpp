#include "html_page.h"

namespace sieve {

namespace {

const char* kStyle = R"(body{font-family:sans-serif;margin:1.5em;color:#222}
table{border-collapse:collapse;margin:.4em 0}td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}.row{display:flex;flex-wrap:wrap;gap:1.5em}
.diag{background:#dff0d8}.off{background:#f8e0e0}.wrong td{background:#fff4f4}
.legend span{display:inline-block;width:.8em;height:.8em;margin:0 .3em}
img{image-rendering:pixelated;border:0}h2{border-bottom:1px solid #ddd}img.map{max-width:100%;height:auto}
)";

// Marks the page once every picture has loaded, so a headless browser (and a reader) can tell they all do.
const char* kImageCheck = R"(<script>
window.addEventListener('load', function () {
  var images = Array.prototype.slice.call(document.images);
  var shown = images.filter(function (i) { return i.complete && i.naturalWidth > 0; }).length;
  document.getElementById('image-check').textContent = shown + ' of ' + images.length + ' pictures shown';
});
</script>
)";

}  // namespace

std::string htmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string htmlPageStart(const std::string& title) {
  return "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>" + htmlEscape(title) +
         "</title><style>" + std::string(kStyle) + "</style></head><body>\n";
}

std::string htmlImageCheckSpan() {
  return "<span id=image-check>pictures not checked</span>";
}

std::string htmlPageEnd() {
  return std::string(kImageCheck) + "</body></html>\n";
}

}  // namespace sieve
