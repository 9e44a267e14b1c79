#pragma once
/// Results pages rendered from report data (`msp reproduce`, issue 28).
///
/// Note [rendered pages]: a page's words are a template's, its numbers come
/// from the report-data.json files `msp report` writes (Note [report data]),
/// each through a placeholder:
///
///     {{ ID:PATH | STEP | STEP ... }}
///
/// ID names one data set of the page (the manifest's `[[page.data]] id`);
/// PATH walks it: `labels.no-selfplay.final.mean` (a key with a dot in it
/// between quotes: `labels.'gamma-0.99'.final.mean`), with `[N]` for the Nth
/// element of an array, `[key=value,key=value]` for the element whose
/// fields have those values (`comparisons[where=final,a=x,b=y]`), `[*]`
/// for all of them and `[*key=value,...]` for all of those that match (an
/// empty list when none does; the rest of the path is taken in each; a key
/// no element has is an error). A condition is `key=text`, `key!=text`, or
/// a number compared with `<`, `<=`, `>`, `>=`
/// (`runs[*label=selfplay,last_window_mean>=-100] | len`). STEPs reduce a
/// list (`min`, `max`, `sum`, `mean`, `len`; `len` also counts an object's keys,
/// `labels | len`), adjust a list of p-values for
/// multiple comparisons (`holm`: Holm's step-down adjustment, in the list's
/// order; `comparisons[*where=exploration].p_welch | holm | min < 0.05` says
/// whether the family's smallest p survives), transform a number (`x100`,
/// `div1e6`, `div1e3`, `neg`, `abs`, `round`: to the nearest whole number, halves away from zero), and the last formats
/// it: `.3f` (fixed), `+.3f` (with its sign), `int`, `count` (thousands separators: 213,264,150), `+int` and `+count`
/// (with the sign of a positive value), `.2e`, `p` (a p-value: three decimals, "<0.001" below them)... A value that is
/// null or missing is an error, not "n/a": a page must not state what its data does not have.
///
/// A verdict word rests on a condition the renderer evaluates:
///
///     {{#if ID:PATH | STEPS OP NUMBER}}words{{else}}other words{{/if}}
///
/// with OP one of `==`, `!=`, `<`, `<=`, `>`, `>=` (no nesting); a boolean
/// of the data is 1 or 0 there. The other
/// names a page may use are `{{page.commit}}`, `{{page.date}}` and
/// `{{page.version}}`; they belong in its provenance block, the lines from
/// `<!-- provenance -->` to `<!-- /provenance -->`, which a check leaves out
/// (with the run's wall times, which a fresh run does not repeat).
///
/// A template holds no numeral outside its placeholders but those its
/// manifest entry allows (`literals`: "6x6", "1805.11016"); digits inside
/// `code spans`, link targets and HTML comments are names, not results.

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace reports {

/// The data sets of one page, by id, and the page's own names.
struct RenderData {
  std::map<std::string, nlohmann::json> sets;
  std::map<std::string, std::string> page;  ///< commit, date, version (the {{page.NAME}} values)
};

/// `tmpl` with every placeholder and condition filled in from `data`.
/// RenderError naming `what`, the line and the placeholder for a malformed
/// placeholder, an unknown step, or a path that finds nothing.
std::string render_page(std::string_view tmpl, const RenderData& data, const std::string& what);

/// The numerals of `tmpl` outside placeholders, conditions, code spans, link
/// targets and comments that are not in `allowed`, each as "LINE: NUMERAL".
std::vector<std::string> stray_numerals(std::string_view tmpl, const std::vector<std::string>& allowed);

/// `page` without its provenance block (Note [rendered pages]).
std::string without_provenance(std::string_view page);

/// Where two pages first differ outside their provenance blocks, as
/// "line N: committed '...', rendered '...'" naming the first number that
/// differs on that line (or the words when no number does); empty when
/// they agree.
std::string first_difference(std::string_view committed, std::string_view rendered);

}  // namespace reports
