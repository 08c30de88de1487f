"""Post-flash verification, free of Qt: the checks of shared/docs/verify.md, the scripted run
that drives the chassis through them, and the report (JSON, HTML, JUnit XML).

What the window's guided check (and any other caller) uses::

    evidence = Evidence(scale=1.0)          # feed it the link's traffic: evidence.add(item)
    plan = Plan("stand", model="mec", motion=True, boot=False)
    runner = Runner(link, evidence, plan, on_event=callback, operator=None)
    results = runner.run()     # blocking, in a worker thread; zero is sent on every way out
    runner.abort("Stop")       # from any thread: ends within ~10 ms, then zero
    report = build_report(runner.checks, results, runner.measured, plan, port=..., line=...,
                          model_source="--model")
    to_html(report, "zh"), to_junit(report), validate(report) -> [] when it fits the schema
    report["verdict"]          # pass, fail, or incomplete: the run was cut short (never a pass)

``callback(event)`` runs in the runner's thread (hand it to the GUI thread): CheckStarted(id,
title), CheckDone(result, revised), Waiting(what, done_s, total_s, finished), Driving(axis,
command), and last Finished(results, aborted).  ``plan.checks()`` lists the checks the run
will report, in order, before it starts (each with id, title, explanation and limits in both
languages), so a view can show them all grey first.
"""
from __future__ import annotations

import importlib

from .checks import FAIL, INFO, NA, PASS, VERDICTS, WARN, Check, Measured, Result, catalogue
from .evidence import Evidence

# The report's and the runner's names are imported the first time one is asked for: the
# window's health badges import ``verify.live`` (the checks and the evidence) a moment after
# the window shows, often before the first frame is on screen, and need neither (~30 ms).
_LATER = {name: ".report" for name in ("build_report", "load_schema", "to_html", "to_junit",
                                       "validate")}
_LATER.update({name: ".runner" for name in ("CheckDone", "CheckStarted", "Driving", "Finished",
                                            "Plan", "Runner", "Waiting", "axes_for", "overall")})


def __getattr__(name: str):
    module = _LATER.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LATER))


__all__ = [
    "FAIL", "INFO", "NA", "PASS", "VERDICTS", "WARN", "Check", "CheckDone", "CheckStarted",
    "Driving", "Evidence", "Finished", "Measured", "Plan", "Result", "Runner", "Waiting",
    "axes_for", "build_report", "catalogue", "load_schema", "overall", "to_html", "to_junit",
    "validate",
]
