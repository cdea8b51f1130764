#pragma once
/** @file
The report page's templates, embedded at build time from template/ (internal). */

namespace clutterfly::report::internal {

/** template/report.html with @@NAME@@ placeholders. */
extern const char kHtmlTemplate[];
/** template/report.css. */
extern const char kCssTemplate[];
/** template/report.js (an ES module importing 'three' and its OrbitControls). */
extern const char kJsTemplate[];

}  // namespace clutterfly::report::internal
