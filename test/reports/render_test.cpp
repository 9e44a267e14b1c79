// reports/render: placeholders, steps, conditions, the numeral rule, the
// provenance block and the check's first difference (Note [rendered pages]).
#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

#include "reports/error.h"
#include "reports/render.h"

namespace {

using reports::RenderData;
using reports::RenderError;

RenderData sample_data() {
  RenderData d;
  d.sets["d"] = nlohmann::json::parse(R"({
    "horizon": 213264150,
    "labels": {"no-selfplay": {"final": {"mean": -3.98012, "std": 0.0178, "n": 10}, "solved": {"count": 0, "of": 10}}},
    "runs": [{"name": "a/seed-1", "seed": 1, "wall_s": 45.25, "finished": true},
             {"name": "a/seed-2", "seed": 2, "wall_s": 527.5, "finished": false}],
    "comparisons": [{"where": "final", "a": "x", "b": "y", "diff": 0.0772, "p": 0.0031},
                    {"where": "checkpoint", "checkpoint": 100000, "a": "x", "b": "y", "diff": -0.5}],
    "family": [{"p": 0.01}, {"p": 0.04}, {"p": 0.03}, {"p": 0.005}],
    "pair": [{"p": 0.6}, {"p": 0.7}],
    "missing": null,
    "gamma-0.99": {"final": 0.25},
    "name": "control"
  })");
  d.page["commit"] = "abc123";
  return d;
}

std::string render(const std::string& t) { return reports::render_page(t, sample_data(), "t.md"); }

TEST(Render, FormatsNumbersAsTheirStepsSay) {
  EXPECT_EQ(render("{{d:labels.no-selfplay.final.mean | .3f}} ± {{ d:labels.no-selfplay.final.std | .3f }}"),
            "-3.980 ± 0.018");
  EXPECT_EQ(render("{{d:horizon | count}} steps, {{d:horizon | div1e6 | .1f}}M, {{d:horizon}}"),
            "213,264,150 steps, 213.3M, 213264150");
  // An interval's ends with their signs: [-31,342, +5,343], and zero has none.
  EXPECT_EQ(render("[{{d:horizon | neg | +count}}, {{d:horizon | +count}}], {{d:horizon | +int}}, "
                   "{{d:labels.no-selfplay.solved.count | +count}}"),
            "[-213,264,150, +213,264,150], +213264150, 0");
  EXPECT_EQ(render("{{d:comparisons[where=final].diff | +.3f}} and {{d:comparisons[checkpoint=100000].diff | +.2f}}"),
            "+0.077 and -0.50");
  EXPECT_EQ(render("{{d:comparisons[0].p | x100 | .1f}}%, {{d:comparisons[0].p | .1e}}"), "0.3%, 3.1e-03");
  EXPECT_EQ(render("p {{d:comparisons[0].p | p}}, p {{d:labels.no-selfplay.final.std | p}}"), "p 0.003, p 0.018");
  EXPECT_EQ(render("p {{d:comparisons[1].diff | abs | div1e3 | p}}"), "p <0.001");
  EXPECT_EQ(render("{{d:labels.no-selfplay.solved.count}} of {{d:labels.no-selfplay.solved.of}}"), "0 of 10");
  EXPECT_EQ(render("{{d:name}} at {{page.commit}}"), "control at abc123");
  // A key with a dot in it, between quotes.
  EXPECT_EQ(render("{{d:'gamma-0.99'.final | .2f}} {{d:labels.'no-selfplay'.solved.of}}"), "0.25 10");
  EXPECT_THROW(render("{{d:'gamma-0.99.final}}"), RenderError);  // no closing quote
  EXPECT_THROW(render("{{d:'gamma-0.99'x}}"), RenderError);      // the key must end there
}

// Holm's step-down adjustment (Holm 1979), by its definition (what statsmodels' multipletests(method="holm") computes;
// worked by hand): [0.01, 0.04, 0.03, 0.005] -> [0.03, 0.06, 0.06, 0.02]; [0.6, 0.7] -> [1, 1].
TEST(Render, HolmAdjustsAFamilyOfPValuesInItsOrder) {
  EXPECT_EQ(render("{{d:family[*].p | holm | min | .3f}} {{d:family[*].p | holm | max | .3f}} "
                   "{{d:family[*].p | holm | sum | .3f}} {{d:family[*].p | holm | len}}"),
            "0.020 0.060 0.170 4");
  EXPECT_EQ(render("{{d:pair[*].p | holm | min | .3f}} {{d:pair[*].p | holm | max | .3f}}"), "1.000 1.000");
  // The smallest survives at 0.05 (0.005 x 4 = 0.02); not every one does.
  EXPECT_EQ(render("{{#if d:family[*].p | holm | min < 0.05}}survives{{else}}not{{/if}}, "
                   "{{#if d:family[*].p | holm | max < 0.05}}all{{else}}not all{{/if}}"),
            "survives, not all");
  EXPECT_THROW(render("{{d:comparisons[0].p | holm | .3f}}"), RenderError);  // one number is no family
}

TEST(Render, ListsAreReducedBeforeTheyAreFormatted) {
  EXPECT_EQ(render("{{d:runs[*].wall_s | min | .0f}}-{{d:runs[*].wall_s | max | .0f}} s"), "45-528 s");
  EXPECT_EQ(render("{{d:runs[*].seed | len}} runs, {{d:runs[*].wall_s | sum | .2f}} s, mean {{d:runs[*].wall_s | mean "
                   "| round}}"),
            "2 runs, 572.75 s, mean 286");
  EXPECT_EQ(render("seed {{d:runs[name=a/seed-2].seed}}"), "seed 2");
  // Every match, as a list: one comparison is at a checkpoint, none is at 'start'.
  EXPECT_EQ(render("{{d:comparisons[*where=checkpoint].diff | len}} at a checkpoint, {{d:comparisons[*a=x] | len}} "
                   "with x, {{d:comparisons[*where=start] | len}} at the start"),
            "1 at a checkpoint, 2 with x, 0 at the start");
  // An object counted is its keys: one label.
  EXPECT_EQ(render("{{d:labels | len}} label"), "1 label");
  EXPECT_THROW(render("{{d:labels | len | .1f}}"), RenderError);  // an object is counted, nothing more
  EXPECT_THROW(render("{{d:labels | .1f}}"), RenderError);
  EXPECT_THROW(render("{{d:comparisons[*where=final].diff | .2f}}"), RenderError);  // a list needs a reduction
  EXPECT_THROW(render("{{d:comparisons[*wehre=final] | len}}"), RenderError);       // no element has the key
  // Numbers compared: above 100 s, at most 45.25 s, under 45.25 s, not seed 2, and a comparison beside a match.
  EXPECT_EQ(render("{{d:runs[*wall_s>100] | len}} {{d:runs[*wall_s<=45.25] | len}} {{d:runs[*wall_s<45.25] | len}} "
                   "{{d:runs[*seed!=2] | len}} {{d:runs[*wall_s>=-1e3,seed=2].seed | sum}}"),
            "1 1 0 1 2");
  EXPECT_THROW(render("{{d:runs[*wall_s>fast] | len}}"), RenderError);  // a comparison needs a number
  EXPECT_THROW(render("{{d:runs[*=2] | len}}"), RenderError);           // no key
  EXPECT_THROW(render("{{d:comparisons[].diff}}"), RenderError);
  EXPECT_THROW(render("{{d:runs[*].wall_s | .1f}}"), RenderError);
  EXPECT_THROW(render("{{d:runs[*].wall_s}}"), RenderError);
}

TEST(Render, ConditionsDecideTheVerdictWord) {
  EXPECT_EQ(render("{{#if d:comparisons[where=final].p < 0.05}}supported{{else}}not supported{{/if}}."), "supported.");
  EXPECT_EQ(render("{{#if d:comparisons[where=final].p >= 0.05}}null{{else}}an effect of {{d:comparisons[0].diff | "
                   ".2f}}{{/if}}"),
            "an effect of 0.08");
  EXPECT_EQ(render("{{#if d:labels.no-selfplay.solved.count == 0}}none solves{{/if}}"), "none solves");
  // A boolean is 1 or 0 (`interval_excludes_zero == 1`).
  EXPECT_EQ(
      render("{{#if d:runs[0].finished == 1}}done{{else}}running{{/if}}, {{#if d:runs[1].finished == 1}}done{{else}}"
             "running{{/if}}"),
      "done, running");
  EXPECT_EQ(render("{{#if d:runs[*].seed | len > 3}}many{{/if}}"), "");
  EXPECT_EQ(render("{{#if d:runs[*].wall_s | max > d:runs[*].wall_s | min}}spread{{/if}}"), "spread");
}

TEST(Render, WhatTheDataDoesNotHaveIsAnErrorNamingTheLine) {
  try {
    render("line one\n{{d:labels.memory.final.mean | .3f}}");
    FAIL() << "no error";
  } catch (const RenderError& e) {
    EXPECT_NE(std::string(e.what()).find("t.md:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("memory"), std::string::npos) << e.what();
  }
  EXPECT_THROW(render("{{d:missing | .3f}}"), RenderError);                  // null
  EXPECT_THROW(render("{{d:labels.no-selfplay.final.mean}}"), RenderError);  // a fraction needs a format
  EXPECT_THROW(render("{{d:horizon | bogus}}"), RenderError);
  EXPECT_THROW(render("{{e:horizon}}"), RenderError);
  EXPECT_THROW(render("{{d:comparisons[where=none].diff | .3f}}"), RenderError);
  EXPECT_THROW(render("{{d:runs[5].seed}}"), RenderError);
  EXPECT_THROW(render("{{d:horizon"), RenderError);
  EXPECT_THROW(render("{{#if d:horizon > 1}}open"), RenderError);
  EXPECT_THROW(render("{{#if d:horizon ~ 1}}x{{/if}}"), RenderError);
  EXPECT_THROW(render("{{page.nothing}}"), RenderError);
  EXPECT_THROW(render("{{d:labels.no-selfplay.final.mean | count}}"), RenderError);  // not whole
}

TEST(Render, StrayNumeralsAreFoundOutsidePlaceholdersCodeLinksAndComments) {
  const std::string t =
      "Ten seeds, {{d:horizon | count}} steps, `configs/x-10.toml`, [report](r/seed-9/report.md), <!-- 2026 -->\n"
      "a 6x6 map, arXiv 1805.11016, and 0.018 typed by hand\n```\nmsp -j 2\n```\n";
  const std::vector<std::string> stray = reports::stray_numerals(t, {"6x6", "1805.11016"});
  ASSERT_EQ(stray.size(), 1u);
  EXPECT_EQ(stray[0], "2: 0.018");
  EXPECT_EQ(reports::stray_numerals("{{#if d:x < 0.05}}y{{/if}} at the 0.05 level", {"0.05"}).size(), 0u);
  EXPECT_EQ(reports::stray_numerals("Table 2", {}).size(), 1u);
}

TEST(Render, TheProvenanceBlockIsLeftOutOfTheComparison) {
  const std::string a =
      "# P\n\nvalue -3.980 here\n<!-- provenance -->\ncommit abc, 12.5 s\n<!-- /provenance -->\nend\n";
  const std::string b =
      "# P\n\nvalue -3.980 here\n<!-- provenance -->\ncommit def, 13.1 s\n<!-- /provenance -->\nend\n";
  EXPECT_EQ(reports::first_difference(a, b), "");
  EXPECT_EQ(reports::without_provenance(a), reports::without_provenance(b));
  const std::string c = "# P\n\nvalue -3.981 here\n<!-- provenance -->\ncommit def\n<!-- /provenance -->\nend\n";
  EXPECT_EQ(reports::first_difference(a, c),
            "line 3: the page says -3.980 where its data gives -3.981: 'value -3.980 here'");
  EXPECT_NE(reports::first_difference(a, "# P\n\nvalue -3.980 there\n").find("line 3"), std::string::npos);
  EXPECT_NE(reports::first_difference(a + "more\n", a).find("line 8: the page says 'more'"), std::string::npos);
}

}  // namespace
