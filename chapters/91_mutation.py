# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Appendix: mutation testing of the library
#
# > How many single edits of each library module its own tests notice, raw and over the edits
# > judged equivalent, whether an assertion on a value or an exception noticed them, which edits
# > survive, and for which state of the library all this was measured.
#
# A test suite that passes says little by itself: it would also pass if it asserted nothing.
# Mutation testing asks the converse question. Make one small edit to a library module — swap
# `+` for `-`, `<` for `<=`, shift a constant by one, negate a condition, run a loop zero times —
# and run the tests that belong to the module. If some test fails, the edit (the *mutant*) is
# *killed*; if all pass, it *survived*, and the tests cannot tell the edited program from the
# real one. Some survivors are *equivalent*: the edit changes no behaviour at all (a tolerance
# that only the last digit sees, a branch that cannot be reached), and no test could kill them.
# They are judged by hand and listed with the reason in `data/mutation/equivalent.json`, so
# each score is given twice: raw, and over the mutants not judged equivalent.
#
# How a mutant was killed matters as much as whether. A test whose *assertion on a value* fails
# has noticed a wrong number. A test that stops on an *exception* — a shape error, an index out
# of range, one of the library's own self-checks — has noticed only that the program broke; a
# mutant that returns a wrong value of the right shape would pass it. The pytest plugin of
# `ftcbook.book.mutation` reads every failure of a mutant's own test run and tells the two
# apart: an `AssertionError` (or `pytest.raises` that saw no error, or a strict expected
# failure that passed) raised in a test is an assertion; anything else, or an assertion raised
# inside the library, is an exception. The run goes on past exceptions and ends at the first
# assertion that fails, so a mutant is killed *by an assertion* when any of its tests asserted
# on the wrong value, and *by an exception* only when every failure was a crash; which test
# happened to run first does not decide. A mutant stopped at its time limit is a third kind, a
# timeout, counted as killed.
#
# `make mutate` runs `pipelines/mutation.py`; this page only reads what it wrote. The edits are made
# by cosmic-ray on the real source, in copies of the tree (never in the checkout). Every module with
# code gets the same number of edits, at places drawn with a fixed seed, one cosmic-ray operator at
# each place; each mutant runs, up to its first failed assertion, the test files that import its
# module (or, for a module no test imports, those importing the nearest modules that import it). The
# chapter executions and the pipeline re-runs are never run against a mutant: minutes each. Every
# selected test file first runs once unmutated; its time sets the limit, and a file failing
# unmutated is left out. The run takes about an hour on two cores, so neither `make test` nor `make
# pipelines` runs it: its results are reported as measured at the library state recorded with them,
# and the last section says how far the library has moved since.

# %%
from collections import Counter

import matplotlib.pyplot as plt
import numpy as np

from ftcbook.book import mutation as mu
from ftcbook.book.layout import ROOT
from ftcbook.book.manifest import read_json
from ftcbook.book.tables import show_table

DATA = ROOT / "data" / "mutation"
scores, mutants = (read_json(DATA / f"{n}.json", "mutate") for n in ("scores", "mutants"))
state, timing = (read_json(DATA / f"{n}.json", "mutate") for n in ("library_state", "timing"))
manifest = read_json(DATA / "mutation.manifest.json", "mutate")
rows = {m.removeprefix("lib/ftcbook/"): r for m, r in scores["rows"].items() if m != "total"}
total = scores["rows"]["total"]

# %% [markdown]
# ## How the run was made
#
# The settings the pipeline recorded: the seed and the number of edits per module, how many
# modules were measured and how many edits cosmic-ray could have made in them (the pool the
# sample is drawn from), the operators and test files left out and why, and the machine. The
# times are wall-clock on a shared machine; the CPU seconds (of every test process, summed)
# are the better measure of the work.
#
# cosmic-ray's operators used: every arithmetic operator replaced by another (`+ - * / // %
# **`), every comparison by another (`<` by `<=`, `==` by `!=`, `is` by `is not`, …), a unary
# operator changed or removed, `not` added before a condition, `True` and `False` swapped, `and`
# and `or` swapped, a number shifted, a `for` loop run zero times, `break` and `continue`
# swapped, and an `except` clause made to catch nothing. Left out: a replacement *by* a bit
# operator (on the library's floats and arrays `x | y` only raises `TypeError`, a crash any test
# sees) and the removal of a decorator (a `@dataclass` or `@property` removed breaks every use,
# a cache removed changes nothing); edits inside type annotations are not made either, since
# the annotations are never evaluated.
#
# A mutant whose test run never started — pytest stopped while loading `tests/conftest.py`,
# which imports the library, before the plugin could see a test — has neither an outcome nor a
# kill kind: it is listed apart below and counted in no score. It broke the import of the
# library, so a test run would have failed; but no test was asked.

# %%
print(f"seed {scores['seed']}, {scores['per module']} edits per module, {scores['modules']} "
      f"modules, {total['mutants']} mutants drawn from {scores['candidates']} possible edits")
for what, reasons in (("operators", scores["skipped operators"]),
                      ("test files", scores["excluded tests"]),
                      ("modules", scores["excluded modules"])):
    for name, why in reasons.items():
        print(f"left out ({what}): {name} — {why}")
print("replacements by a bit operator left out:", ", ".join(scores["bit operators"]))
cpu = [s["cpu"] for s in timing["mutant s"].values() if s["cpu"] is not None]
m = timing["machine"]
print(f"{m['cpu_count']} cores ({m['machine']}), {timing['jobs']} workers; the test runs took "
      f"{timing['test runs wall s'] / 60:.0f} min of wall time summed over the workers and "
      f"{timing['test runs cpu s'] / 60:.0f} min CPU; a mutant's run {np.median(cpu):.1f} s CPU "
      f"(median); the last invocation {timing['wall s'] / 60:.1f} min (results cached before)")
print("mutants whose test run did not start (pytest stopped before it ran a test; not counted):",
      ", ".join(scores["errors"]) or "none")
assert len(mutants) == total["mutants"] + len(scores["errors"]), "every mutant is counted"
assert all(r["mutants"] <= scores["per module"] for r in rows.values())

# %% [markdown]
# ## Reading the scores
#
# A sample is not a census. With a few edits per module, a module's score moves in steps of
# one over that number: one more survivor is a large step, and two modules with the same true
# share of killable edits can show different scores by the luck of the draw. The total, over
# all modules together, is the steadier number; its standard error, printed below the table, is
# that of a share estimated from that many independent draws. The seed is fixed, so a second
# run on the same library draws the same edits and answers the same questions again: a change
# in the score between two runs is a change of the library or of its tests, not of the sample.
# A larger `--per-module` keeps the edits already drawn and adds others (the sample of *k* is
# the start of the sample of *k* + 1), and an interrupted run resumes from
# `build/mutation/cache.json`.
#
# The tests run against a module are chosen by imports, not by coverage: a module that only
# the chapters exercise, or that the tests reach only through other modules, is measured by
# whatever tests import it or its nearest importers — possibly none. The chapters assert their
# claims too, but one chapter takes minutes, and running them for every mutant would cost days.
# So a low score here can mean either that the module's behaviour is not pinned by a value, or
# that it is pinned only by a chapter; the table's first column says how its tests were found.
#
# ## Score per module
#
# For each module: how its tests were found (`direct`: files that import it; `through N
# modules`: files importing the modules that import it; `no test`: none, so every edit
# survives untested), the mutants, how many were killed (timeouts included) and survived, how
# many survivors are judged equivalent, the two scores, and the kills by kind. The total row
# is checked against the sum of the rows, and every row against a recount of the per-mutant
# records (`mutants.json`).

# %%
COUNTS = ["mutants", "killed", "survived", "equivalent", "assertion", "exception", "timeout"]
table = {m: {"tests": scores["selection"]["lib/ftcbook/" + m]["via"], **r} for m, r in rows.items()}
show_table({**table, "**total**": {"tests": "", **total}}, ["tests", *COUNTS[:4], "score",
           "score non-equivalent", *COUNTS[4:]], index="module",
           fmt={"score": ".2f", "score non-equivalent": ".2f"})
recount = {m: Counter() for m in rows}   # the scores recounted from the per-mutant records
for m in mutants:
    if m["outcome"] in ("killed", "timeout", "survived"):
        c = recount[m["module"].removeprefix("lib/ftcbook/")]
        c["mutants"] += 1
        c.update(["survived"] if m["outcome"] == "survived" else ["killed", m["kind"]])
assert all(rows[k][f] == c[f] for k, c in recount.items() for f in COUNTS if f != "equivalent")
assert all(total[f] == sum(r[f] for r in rows.values()) for f in COUNTS)
se = np.sqrt(total["score"] * (1 - total["score"]) / total["mutants"])
print(f"total raw score {total['score']:.3f} ± {se:.3f} (one standard error of the sample)")
untested = [m for m, t in table.items() if t["tests"] == "no test"]
print(f"{len(untested)} modules without a test that reaches them:", ", ".join(untested) or "none")

# %% [markdown]
# ## Totals, kill kinds and the targets
#
# Issue 20 set three targets for the suite: at least 90 % of the non-equivalent mutants killed
# over the whole library, no module below 80 %, and at least two thirds of the kills from an
# assertion on a value. They are measured here, not asserted: the page reports the suite as it
# was at the run. A module whose every survivor is judged equivalent has no non-equivalent
# score and is left out of the second target.

# %%
kills = total["killed"]
share = {k: total[k] / kills if kills else 0.0 for k in ("assertion", "exception", "timeout")}
print(f"killed {kills} of {total['mutants']} ({total['score']:.0%} raw, "
      f"{total['score non-equivalent'] or 0:.0%} of the non-equivalent); kills by assertion "
      f"{share['assertion']:.0%}, by exception {share['exception']:.0%}, by timeout "
      f"{share['timeout']:.0%}")
live = {m: r["score non-equivalent"] for m, r in rows.items()
        if r["score non-equivalent"] is not None}
worst = min(live, key=live.get)
targets = [("non-equivalent killed, whole library", "≥ 90 %", total["score non-equivalent"],
            (total["score non-equivalent"] or 0) >= 0.9),
           ("lowest module (non-equivalent)", "≥ 80 %", f"{live[worst]:.0%} ({worst})",
            live[worst] >= 0.8),
           ("kills by an assertion", "≥ 2/3", share["assertion"], share["assertion"] >= 2 / 3)]
show_table(targets, ["target", "wanted", "measured", "met"], fmt=".2f")
assert not kills or abs(sum(share.values()) - 1) < 1e-12, "every kill has one kind"

# %% [markdown]
# The figure gathers the modules by subpackage (a module at the top of the package, such as
# `compiler.py`, stands alone): the share of their mutants killed (raw and over
# the non-equivalent), and how the kills came about. A tall exception bar beside a short
# assertion bar is a folder whose tests mostly notice crashes, not wrong numbers.

# %%
subs = sorted({m.split("/")[0] for m in rows})      # a subpackage, or a top-level module
agg = {s: {k: sum(r[k] for m, r in rows.items() if m.split("/")[0] == s) for k in COUNTS}
       for s in subs}
x, bottom = np.arange(len(subs)), np.zeros(len(subs))
fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.6))
a1.bar(x - 0.2, [agg[s]["killed"] / agg[s]["mutants"] for s in subs], 0.4, label="raw")
a1.bar(x + 0.2, [agg[s]["killed"] / max(agg[s]["mutants"] - agg[s]["equivalent"], 1)
                 for s in subs], 0.4, label="non-equivalent")
a1.axhline(0.9, color="k", lw=0.8, ls="--")
a1.set(ylabel="share of mutants killed", ylim=(0, 1.05), title="Score by subpackage")
for kind in ("assertion", "exception", "timeout"):
    a2.bar(x, [agg[s][kind] for s in subs], 0.6, bottom=bottom, label=kind)
    bottom += [agg[s][kind] for s in subs]
a2.set(ylabel="kills", title="Kills by kind")
for ax in (a1, a2):
    ax.set_xticks(x, [s if s.endswith(".py") else f"{s}/" for s in subs], rotation=45,
                  ha="right")
    ax.legend(fontsize=8)
fig.tight_layout()
plt.show()
assert bottom.sum() == total["killed"]

# %% [markdown]
# ## The surviving mutants
#
# Every survivor, with the line it edits before and after the edit, the test files' route to
# the module and, where it is judged equivalent, the reason. A survivor that is not equivalent
# is a behaviour the tests do not pin: a test that would fail on it is the fix. The fix is a
# test of the behaviour, not of the edit: a test written to kill one mutant tends to pin that
# one line, while a test that compares the function's result with a value worked by hand or
# by an independent computation kills the mutant and its neighbours that were not drawn.
# Survivors cluster in a few kinds: code no test runs (a command-line entry point, a branch
# for an input no test gives), test data that never varies (every case square, every seed an
# integer), formulas checked only as inequalities or for consistency with themselves, and
# assertions that a drawn example can skip.

# %%
equivalent = scores["equivalent"]
survivors = [{"module": r["module"].removeprefix("lib/ftcbook/"), "line": r["line"],
              "operator": r["operator"], "before": f"`{r['before']}`", "after": f"`{r['after']}`",
              "equivalent": equivalent.get(r["id"], "—")}
             for r in mutants if r["outcome"] == "survived"]
if survivors:
    show_table(survivors)
assert len(survivors) == total["survived"]
assert sum(s["equivalent"] != "—" for s in survivors) == total["equivalent"]

# %% [markdown]
# ## The mutants judged equivalent
#
# The hand-kept list, restricted to the mutants of this sample, with the reason each edit
# cannot change what the library computes. A mutant on the list that a test killed would not
# be equivalent after all; none may be, and the score counts only the survivors.

# %%
outcome = {r["id"]: r["outcome"] for r in mutants}
if equivalent:
    show_table([[k, v] for k, v in equivalent.items()], ["mutant", "why it is equivalent"])
assert all(outcome[k] == "survived" for k in equivalent), "an 'equivalent' mutant was killed"
print("listed but not in this sample:", scores["equivalent not in this sample"] or "none")

# %% [markdown]
# ## Before and after
#
# When a run measures another library state than the run before it, the pipeline keeps the
# earlier run's scores beside its own (`previous_scores.json`). Per module found in both runs,
# and for the whole library: the score over the non-equivalent mutants, the kills by assertion
# and the survivors, then and now. A module whose code changed between the runs was given a new
# sample of edits, so its two scores answer different questions; a module whose tests alone
# changed was asked the same questions again, and there the change is the tests' doing. The
# totals are recounted from the earlier run's rows, as the present ones are above. Between the
# first run and the second, the tests were written against the first run's survivors: each
# group of modules got tests of the behaviour a survivor showed unpinned, not of the edit
# itself, and edits found equivalent on reading were listed with the reason instead.

# %%
PREV = DATA / "previous_scores.json"
if PREV.exists():
    then = read_json(PREV, "mutate")["rows"]
    pairs = mu.compare_runs(then, scores["rows"])
    show_table(pairs, index="module", fmt={"score non-equivalent then": ".2f",
                                           "score non-equivalent now": ".2f"})
    assert then["total"]["killed"] == sum(r["killed"] for m, r in then.items() if m != "total")
    print(f"then {then['total']['killed']} of {then['total']['mutants']} killed, now "
          f"{total['killed']} of {total['mutants']}; modules in both runs: {len(pairs) - 1}")
else:
    print("no earlier run is recorded")

# %% [markdown]
# ## Which library the results are for
#
# The run recorded the SHA-256 of every module it measured and of every test file it ran
# (`library_state.json`, itself hashed in the run's manifest). Compared with the files as they
# are now: a module changed since may score differently today, and a test file changed since
# may kill more or fewer. `make mutate` measures again. Nothing here is stale in the sense of
# `make pipelines`: the run is not one of the pipelines that the book re-runs when an input
# changes (it would re-run on every edit of any module, for an hour), and the chapter-execution
# tests read its committed artifacts, checked against their manifest, whatever the library
# has become since. What the numbers describe is said here instead.

# %%
changes = mu.state_changes(state, ROOT)
print(f"run on {manifest['platform']}, Python {manifest['versions']['python']}; "
      f"{len(state['library'])} modules and {len(state['tests'])} test files recorded")
for what, files in changes.items():
    names = ", ".join(f.removeprefix("lib/ftcbook/") for f in files[:12])
    print(f"{what} since the run: {len(files)}" + (f" ({names}{', …' * (len(files) > 12)})"
                                                   if files else ""))
assert {"lib/ftcbook/" + m for m in rows} <= set(state["library"]), "a module was not recorded"
