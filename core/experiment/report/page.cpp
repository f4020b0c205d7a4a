#include "core/experiment/report/page.h"

#include "core/base/format.h"

namespace nrlab::report {

namespace {

const char* kStyle = R"(
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:2em auto;max-width:1300px;padding:0 1em;color:#222}
h1{font-size:1.6em}h2{font-size:1.25em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;font-size:.9em;margin:.5em 0}th,td{border:1px solid #ddd;padding:.25em .5em;text-align:right}
th{background:#f3f3f3}td.l,th.l{text-align:left}tr.front td{background:#fff7d6}
pre{background:#f6f6f6;padding:.8em;overflow:auto;font-size:.85em;max-height:30em}
figure{display:inline-block;margin:.4em;vertical-align:top}figure img{max-width:100%}
.figs figure img{width:620px}.row{display:flex;flex-wrap:wrap}.row figure{flex:0 0 auto}.row figure img{width:300px;image-rendering:pixelated}
.crop img{width:192px!important}figcaption{font-size:.8em;color:#555;max-width:320px}
.panel{border:1px solid #e5e5e5;margin:.8em 0;padding:.4em}.caption{font-weight:600;margin:.2em .4em}
.warn{color:#a00}.n{color:#777;font-size:.85em}.ok{color:#070}.failed,.timeout{color:#a00}
)";

/// Marks the page as checked once every image has loaded (a browser test reads the marker) and
/// reports broken images on the console.
const char* kImageCheck = R"(<script>
window.addEventListener('load', function () {
  var broken = [];
  document.querySelectorAll('img').forEach(function (img) {
    if (!img.complete || img.naturalWidth === 0) broken.push(img.getAttribute('src'));
  });
  broken.forEach(function (src) { console.error('image did not load: ' + src); });
  document.body.setAttribute('data-images', broken.length ? 'broken:' + broken.length : 'ok');
  document.body.setAttribute('data-image-count', String(document.images.length));
});
</script>)";

const char* kProtocol =
    "<p class=n>Metrics: PSNR and SSIM on the linear images clamped to [0, 1] and sRGB-encoded "
    "(SSIM: Wang et al. 2004, 11x11 Gaussian window, &sigma; = 1.5, valid windows); MSE, RMSE "
    "and relMSE (&epsilon; = 0.01) on linear radiance. Times are the run's own render or "
    "training time; wall time includes set-up and evaluation. Memory is the run's peak resident "
    "memory.</p>\n";

}  // namespace

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string page(const std::string& title, const std::string& body) {
  return format(
      "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>{}</title>"
      "<meta name=viewport content=\"width=device-width, initial-scale=1\"><style>{}</style>"
      "</head>\n<body data-images=pending>\n{}\n{}\n</body></html>\n",
      esc(title), kStyle, body, kImageCheck);
}

std::string provenance_html(const Json& summary) {
  const Json* p = summary.find("provenance");
  if (!p) return "";
  std::string h = "<table>";
  for (const auto& [k, v] : p->as_object())
    h += format("<tr><th class=l>{}</th><td class=l>{}</td></tr>", esc(k),
                esc(v.is_string() ? v.as_string() : v.dump()));
  if (const Json* t = summary.find("threads"))
    h += format("<tr><th class=l>threads</th><td class=l>{}</td></tr>", t->dump());
  if (const Json* f = summary.find("finished_at"))
    h += format("<tr><th class=l>finished</th><td class=l>{}</td></tr>", esc(f->as_string()));
  return h + "</table>\n";
}

std::string protocol_html() {
  return kProtocol;
}

}  // namespace nrlab::report
