"""The verification report: JSON (``"schema": 1``, the source of truth), and rendered from it
one self-contained HTML page (verdict first, the table, an inline SVG chart per step response,
prints on A4, English or Chinese) and JUnit XML for a production line's CI.

``report.schema.json`` beside this module describes the JSON; ``validate`` checks a report
against it (the subset of JSON Schema the file uses: type, enum, const, required, properties,
additionalProperties, items, minimum, pattern, if/then/else).
"""
from __future__ import annotations

import html
import json
import math
import pathlib
import platform
import re
import time
import xml.etree.ElementTree as ET
from typing import Mapping, Sequence

import numpy as np

from .checks import STAND_REMARK, Check, Measured, Result, catalogue, unit_in
from .runner import Plan, axes_for, overall

SCHEMA_VERSION = 1
SCHEMA_PATH = pathlib.Path(__file__).with_name("report.schema.json")
CHART_POINTS = 240


def _num(x: float) -> float | None:
    return round(float(x), 4) if x is not None and math.isfinite(x) else None


def step_charts(measured: Measured) -> list[dict]:
    """Each step response as a small series: time from the + command (s), the reported value of
    the measured axis and the commanded one."""
    out = []
    for s in measured.steps:
        w = measured.evidence.window(s.t_plus - 0.2, s.t_end)
        i = ("vx", "vy", "vz").index(s.axis)
        keep = np.unique(np.linspace(0, len(w) - 1, min(len(w), CHART_POINTS)).astype(int)) \
            if len(w) else np.empty(0, int)
        t = w.t[keep] - s.t_plus
        commanded = np.where(t < 0, 0.0, np.where(
            t < s.t_minus - s.t_plus, s.command[i],
            np.where(t < s.t_zero - s.t_plus, s.minus[i], 0.0)))
        out.append({
            "axis": s.axis, "command": list(s.command), "minus": list(s.minus),
            "t_minus": _num(s.t_minus - s.t_plus), "t_zero": _num(s.t_zero - s.t_plus),
            "t": [round(float(x), 3) for x in t],
            "reported": [round(float(x), 4) for x in w[s.axis][keep]],
            "commanded": [round(float(x), 4) for x in commanded],
        })
    return out


def result_json(check: Check, result: Result) -> dict:
    value = result.value
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    return {
        "id": result.id,
        "title": {"en": check.title.en, "zh": check.title.zh},
        "explanation": {"en": check.explain.en, "zh": check.explain.zh},
        "setups": list(check.setups),
        "optional": check.optional,
        "info": check.info,
        "verdict": result.verdict,
        "value": value,
        "unit": result.unit,
        "limit": result.limit,
        "limits": dict(check.limits),
        "why": {"en": result.why.en, "zh": result.why.zh},
        "detail": {k: v for k, v in result.detail.items()},
    }


# How a person names the model, where the report says it is unknown.
_NAME_THE_MODEL = {"command line": (" (no --model)", "give --model"),
                   "window": ("", "pick the model")}
_PARITY_LETTERS = {"none": "N", "even": "E", "odd": "O", "mark": "M", "space": "S"}


def run_remarks(model: str, scale: float, setup: str, lang: str, *, front: str) -> list[str]:
    """What a report remarks about its run, the same from the command line and the window
    (``front``: "command line" or "window" says how the person names the model)."""
    why, fix = _NAME_THE_MODEL[front]
    remarks = []
    if model == "unknown":
        remarks.append(f"The model is unknown{why}: motion checks vx and vz only; {fix} for "
                       "mecanum/omni (vy) and Ackermann (a turn with vx).")
    if scale != 1.0:
        remarks.append(f"Simulated chassis at {scale:g}× real time; every time in this report is "
                       "the chassis's.")
    if setup == "stand":
        remarks.append(STAND_REMARK.get(lang))
    return remarks


def port_and_line(url: str, device: str, settings, identity) -> tuple[dict, dict]:
    """The report's ``port`` and ``line`` for a link opened at ``url`` (now ``device``) with
    ``settings`` (a LineSettings), through the USB adapter ``identity`` (None: not USB)."""
    usb = ({"vid": f"{identity.vid:04x}", "pid": f"{identity.pid:04x}",
            "serial_number": identity.serial_number, "location": identity.location}
           if identity else None)
    parity = _PARITY_LETTERS.get(settings.parity, "?")
    return ({"url": url, "device": device, "usb": usb},
            {"baud": settings.baud, "framing": f"{settings.data_bits}{parity}{settings.stop_bits:g}",
             "flow": settings.flow, "dtr": settings.dtr, "rts": settings.rts})


def build_report(checks: Sequence[Check], results: Sequence[Result], measured: Measured,
                 plan: Plan, *, port: Mapping, line: Mapping, model_source: str,
                 firmware: Mapping | None = None, operator: str = "", notes: str = "",
                 remarks: Sequence[str] = (), motion_confirmed_by: str = "",
                 started: float | None = None, duration_s: float = 0.0,
                 tool_version: str = "", capture: str | None = None, aborted: str = "",
                 time_scale: float = 1.0) -> dict:
    """The report as a JSON-ready dict (everything verify.md lists under "The report")."""
    by_id = {c.id: c for c in checks}
    counts = {v: 0 for v in ("pass", "warn", "fail", "n/a", "info")}
    for r in results:
        counts[r.verdict] += 1
    started = time.time() if started is None else started
    return {
        "schema": SCHEMA_VERSION,
        "tool": {"name": "wheeltec-assistant", "version": tool_version},
        "date": time.strftime("%Y-%m-%dT%H:%M:%S%z", time.localtime(started)),
        "host": {"os": platform.platform(), "system": platform.system(),
                 "python": platform.python_version(), "node": platform.node()},
        "port": dict(port),
        "line": dict(line),
        "setup": plan.setup,
        "model": {"name": plan.model, "source": model_source,
                  "axes": [a for a, _, _ in axes_for(plan.model)]},
        "firmware": dict(firmware) if firmware else None,
        "operator": operator,
        "notes": notes,
        "remarks": list(remarks),
        "motion": {"planned": plan.setup != "bench", "confirmed": plan.motion,
                   "confirmed_by": motion_confirmed_by, "state": measured.motion},
        "boot_watched": plan.boot,
        "time_scale": time_scale,
        "duration_s": round(duration_s, 2),
        "aborted": aborted,
        "capture": capture,
        "link_counts": measured.evidence.counts(),
        "checks": [result_json(by_id[r.id], r) for r in results],
        "steps": step_charts(measured),
        "summary": counts,
        "verdict": overall(results, aborted),
    }


# -- the schema (a small validator for the subset the file uses) ----------------------------------

def load_schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


_TYPES = {"object": dict, "array": list, "string": str, "boolean": bool, "null": type(None)}


def validate(doc: object, schema: Mapping | None = None, path: str = "$") -> list[str]:
    """The places where ``doc`` breaks ``schema`` (the repo's report schema by default)."""
    schema = load_schema() if schema is None else schema
    errors: list[str] = []
    if "$ref" in schema:
        name = schema["$ref"].rsplit("/", 1)[-1]
        return validate(doc, {**load_schema()["$defs"][name]}, path)
    types = schema.get("type")
    if types is not None:
        types = [types] if isinstance(types, str) else types
        if not any(_is(doc, t) for t in types):
            return [f"{path}: {type(doc).__name__} is not {'/'.join(types)}"]
    if "const" in schema and doc != schema["const"]:
        errors.append(f"{path}: {doc!r} is not {schema['const']!r}")
    if "enum" in schema and doc not in schema["enum"]:
        errors.append(f"{path}: {doc!r} is not one of {schema['enum']}")
    if "minimum" in schema and _is(doc, "number") and doc < schema["minimum"]:
        errors.append(f"{path}: {doc} < {schema['minimum']}")
    if "pattern" in schema and isinstance(doc, str) and not re.search(schema["pattern"], doc):
        errors.append(f"{path}: {doc!r} does not match {schema['pattern']}")
    if isinstance(doc, dict):
        for key in schema.get("required", ()):
            if key not in doc:
                errors.append(f"{path}: {key} is missing")
        props = schema.get("properties", {})
        extra = schema.get("additionalProperties", True)
        for key, value in doc.items():
            if key in props:
                errors += validate(value, props[key], f"{path}.{key}")
            elif extra is False:
                errors.append(f"{path}: {key} is not allowed")
            elif isinstance(extra, dict):
                errors += validate(value, extra, f"{path}.{key}")
    if isinstance(doc, list) and "items" in schema:
        for i, item in enumerate(doc):
            errors += validate(item, schema["items"], f"{path}[{i}]")
    if "if" in schema:  # e.g. an aborted run's verdict is "incomplete", and only then
        branch = "then" if not validate(doc, schema["if"], path) else "else"
        if branch in schema:
            errors += validate(doc, schema[branch], path)
    return errors


def _is(doc: object, t: str) -> bool:
    if t == "number":
        return isinstance(doc, (int, float)) and not isinstance(doc, bool)
    if t == "integer":
        return isinstance(doc, int) and not isinstance(doc, bool)
    return isinstance(doc, _TYPES[t])


# -- HTML -----------------------------------------------------------------------------------------

_WORDS = {
    "en": {"title": "Chassis verification", "pass": "PASS", "fail": "FAIL", "warn": "warn",
           "n/a": "n/a", "info": "info", "check": "Check", "verdict": "Verdict", "value": "Value",
           "limit": "Limit", "why": "Why", "setup": "Setup", "model": "Model", "port": "Port",
           "firmware": "Firmware", "operator": "Operator", "notes": "Notes", "date": "Date",
           "tool": "Tool", "host": "Host", "line": "Line", "steps": "Step responses",
           "reported": "reported", "commanded": "commanded", "details": "About the checks",
           "none": "none given", "remarks": "Remarks", "duration": "Duration",
           "aborted": "Aborted", "capture": "Capture", "summary": "Summary",
           "incomplete": "INCOMPLETE", "unfinished": "The run did not finish"},
    "zh": {"title": "底盘验证报告", "pass": "通过", "fail": "不通过", "warn": "警告",
           "n/a": "不适用", "info": "信息", "check": "检查项", "verdict": "结论", "value": "测量值",
           "limit": "限值", "why": "原因", "setup": "设置", "model": "车型", "port": "端口",
           "firmware": "固件", "operator": "操作员", "notes": "备注", "date": "日期",
           "tool": "工具", "host": "主机", "line": "串口参数", "steps": "阶跃响应",
           "reported": "反馈", "commanded": "指令", "details": "检查项说明",
           "none": "未提供", "remarks": "说明", "duration": "用时",
           "aborted": "已中止", "capture": "原始记录", "summary": "汇总",
           "incomplete": "未完成", "unfinished": "检查未完成"},
}
_COLOURS = {"pass": "#1a7f37", "fail": "#cf222e", "warn": "#9a6700", "n/a": "#6e7781",
            "info": "#0969da", "incomplete": "#9a6700"}

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI","Noto Sans CJK SC","Microsoft YaHei",sans-serif;
margin:1.5em auto;max-width:60em;color:#1f2328;font-size:14px}
h1{font-size:1.5em;margin:0 0 .3em}h2{font-size:1.15em;margin:1.2em 0 .4em}
.verdict{font-size:2.2em;font-weight:700;padding:.2em .6em;border-radius:.2em;color:#fff;display:inline-block}
table{border-collapse:collapse;width:100%}th,td{border:1px solid #d0d7de;padding:.25em .45em;
text-align:left;vertical-align:top}th{background:#f6f8fa}td.v{font-weight:700;white-space:nowrap}
dl{display:grid;grid-template-columns:max-content auto;gap:.1em 1em;margin:0}dt{font-weight:600}
dd{margin:0;word-break:break-all}.charts{display:flex;flex-wrap:wrap;gap:.8em}
figure{margin:0}figcaption{font-size:.9em;color:#57606a}.small{font-size:.85em;color:#57606a}
@media print{@page{size:A4;margin:14mm}body{margin:0;max-width:none;font-size:10pt}
tr,figure{page-break-inside:avoid}.verdict{-webkit-print-color-adjust:exact;print-color-adjust:exact}}
"""


def _svg_chart(step: Mapping, words: Mapping[str, str], width: int = 300, height: int = 150) -> str:
    t, rep, cmd = step["t"], step["reported"], step["commanded"]
    if not t:
        return ""
    pad_l, pad_r, pad_t, pad_b = 38, 8, 8, 20
    t0, t1 = min(t), max(t)
    lim = max([abs(v) for v in rep + cmd] + [1e-3]) * 1.15
    sx = lambda x: pad_l + (x - t0) / max(t1 - t0, 1e-9) * (width - pad_l - pad_r)  # noqa: E731
    sy = lambda y: pad_t + (lim - y) / (2 * lim) * (height - pad_t - pad_b)  # noqa: E731
    def poly(ys, colour, dash=""):
        pts = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y in zip(t, ys))
        return (f'<polyline fill="none" stroke="{colour}" stroke-width="1.5"'
                f'{f" stroke-dasharray={chr(34)}{dash}{chr(34)}" if dash else ""} points="{pts}"/>')
    unit = "rad/s" if step["axis"] == "vz" else "m/s"
    return (
        f'<svg width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" role="img">'
        f'<rect x="{pad_l}" y="{pad_t}" width="{width - pad_l - pad_r}" '
        f'height="{height - pad_t - pad_b}" fill="#fff" stroke="#d0d7de"/>'
        f'<line x1="{pad_l}" x2="{width - pad_r}" y1="{sy(0):.1f}" y2="{sy(0):.1f}" stroke="#d0d7de"/>'
        f'<text x="2" y="{sy(lim / 1.15) + 4:.1f}" font-size="9">{lim / 1.15:+.2f}</text>'
        f'<text x="2" y="{sy(-lim / 1.15) + 4:.1f}" font-size="9">{-lim / 1.15:+.2f}</text>'
        f'<text x="{pad_l}" y="{height - 6}" font-size="9">{t0:.1f} s</text>'
        f'<text x="{width - pad_r - 30}" y="{height - 6}" font-size="9">{t1:.1f} s</text>'
        + poly(cmd, "#8c959f", "4 3") + poly(rep, "#0969da")
        + f'<text x="{pad_l + 4}" y="{pad_t + 11}" font-size="10">{html.escape(step["axis"])} '
          f'({unit}): <tspan fill="#0969da">{words["reported"]}</tspan> / '
          f'<tspan fill="#6e7781">{words["commanded"]}</tspan></text></svg>')


def _value_text(c: Mapping, lang: str = "en") -> str:
    v = c["value"]
    if v is None:
        return "–"
    unit = unit_in(c["unit"], lang)
    return f"{v:g} {unit}".strip() if isinstance(v, (int, float)) else str(v)


def _limit_text(c: Mapping, lang: str) -> str:
    """A check's limit in ``lang``: the report keeps the English (schema 1 has one string);
    the Chinese is said again from the same check with the limits the report records."""
    if lang == "zh":
        check = {k.id: k for k in catalogue()}.get(c["id"])
        if check is not None:
            try:
                return check.with_limits(**c["limits"]).limit.get("zh")
            except (KeyError, ValueError, TypeError, IndexError):
                pass  # limits this version does not know: the report's own words
    return c["limit"]


def to_html(report: Mapping, lang: str = "en") -> str:
    """One self-contained page (no script, no external reference)."""
    lang = "zh" if lang.startswith("zh") else "en"
    w = _WORDS[lang]
    e = html.escape
    verdict = report["verdict"]
    colour = _COLOURS[verdict]
    fw = report.get("firmware")
    port = report["port"]
    usb = port.get("usb")
    usb_text = (f" — USB {usb['vid']}:{usb['pid']}" + (f", S/N {usb['serial_number']}"
                if usb.get("serial_number") else "")) if usb else ""
    line = report["line"]
    rows = []
    for c in report["checks"]:
        rows.append(
            f'<tr><td><b>{e(c["title"][lang])}</b><br><span class="small">{e(c["id"])}</span></td>'
            f'<td class="v" style="color:{_COLOURS[c["verdict"]]}">{e(w[c["verdict"]])}</td>'
            f'<td>{e(_value_text(c, lang))}</td><td>{e(_limit_text(c, lang))}</td>'
            f'<td>{e(c["why"][lang])}</td></tr>')
    charts = "".join(
        f'<figure>{_svg_chart(s, w)}<figcaption>{e(s["axis"])}: {s["command"]} / {s["minus"]} → 0'
        f'</figcaption></figure>' for s in report["steps"])
    about = "".join(f'<dt>{e(c["id"])}</dt><dd>{e(c["explanation"][lang])}</dd>'
                    for c in report["checks"])
    s = report["summary"]
    summary = ", ".join(f"{n} {w[k]}" for k, n in s.items() if n)
    meta = [
        (w["date"], report["date"]), (w["setup"], report["setup"]),
        (w["model"], f'{report["model"]["name"]} ({report["model"]["source"]})'),
        (w["port"], f'{port.get("url", "")}{usb_text}'),
        (w["line"], f'{line.get("baud")} {line.get("framing", "")}'.strip()),
        (w["firmware"], f'{fw["name"]} — SHA-256 {fw["sha256"]}' if fw else w["none"]),
        (w["operator"], report["operator"] or w["none"]), (w["notes"], report["notes"] or w["none"]),
        (w["tool"], f'{report["tool"]["name"]} {report["tool"]["version"]}'),
        (w["host"], report["host"]["os"]), (w["duration"], f'{report["duration_s"]:g} s'),
    ]
    if report.get("capture"):
        meta.append((w["capture"], report["capture"]))
    if report.get("aborted"):
        meta.append((w["aborted"], report["aborted"]))
    for remark in report.get("remarks", ()):
        meta.append((w["remarks"], remark))
    dl = "".join(f"<dt>{e(k)}</dt><dd>{e(str(v))}</dd>" for k, v in meta)
    return (
        f'<!DOCTYPE html><html lang="{"zh-CN" if lang == "zh" else "en"}"><head><meta charset="utf-8">'
        f'<title>{e(w["title"])} — {e(w[verdict])}</title><style>{_CSS}</style></head><body>'
        f'<h1>{e(w["title"])}</h1><div class="verdict" style="background:{colour}">{e(w[verdict])}</div>'
        + (f'<p><b>{e(w["unfinished"])}: {e(report["aborted"])}</b></p>' if report.get("aborted") else "")
        + f'<p>{e(w["summary"])}: {e(summary)}</p><dl>{dl}</dl>'
        f'<h2>{e(w["check"])}</h2><table><thead><tr><th>{e(w["check"])}</th><th>{e(w["verdict"])}</th>'
        f'<th>{e(w["value"])}</th><th>{e(w["limit"])}</th><th>{e(w["why"])}</th></tr></thead>'
        f'<tbody>{"".join(rows)}</tbody></table>'
        + (f'<h2>{e(w["steps"])}</h2><div class="charts">{charts}</div>' if charts else "")
        + f'<h2>{e(w["details"])}</h2><dl>{about}</dl></body></html>\n')


# -- JUnit ----------------------------------------------------------------------------------------

def to_junit(report: Mapping) -> str:
    """One testsuite, one testcase per check; n/a is <skipped>, fail is <failure>, warn and info
    pass with the reason in <system-out>.  A run cut short adds a testcase "run" with an
    <error> saying why, so a CI never reads an incomplete run as a pass."""
    checks = report["checks"]
    aborted = report.get("aborted") or ""
    suite = ET.Element("testsuite", {
        "name": f"wheeltec-verify.{report['setup']}",
        "tests": str(len(checks) + bool(aborted)),
        "failures": str(sum(c["verdict"] == "fail" for c in checks)),
        "skipped": str(sum(c["verdict"] == "n/a" for c in checks)),
        "errors": str(int(bool(aborted))), "time": f"{report['duration_s']:g}",
        "timestamp": report["date"],
    })
    props = ET.SubElement(suite, "properties")
    fw = report.get("firmware") or {}
    for name, value in (("model", report["model"]["name"]), ("port", report["port"].get("url", "")),
                        ("firmware", fw.get("name", "")), ("sha256", fw.get("sha256", "")),
                        ("operator", report["operator"]), ("verdict", report["verdict"])):
        ET.SubElement(props, "property", {"name": name, "value": str(value)})
    for c in checks:
        case = ET.SubElement(suite, "testcase", {"classname": f"verify.{report['setup']}",
                                                 "name": c["id"]})
        text = f"{_value_text(c)} (limit {c['limit']}): {c['why']['en']}"
        if c["verdict"] == "fail":
            ET.SubElement(case, "failure", {"message": c["why"]["en"]}).text = text
        elif c["verdict"] == "n/a":
            ET.SubElement(case, "skipped", {"message": c["why"]["en"]})
        else:
            ET.SubElement(case, "system-out").text = f"{c['verdict']}: {text}"
    if aborted:
        case = ET.SubElement(suite, "testcase", {"classname": f"verify.{report['setup']}",
                                                 "name": "run"})
        ET.SubElement(case, "error", {"message": f"the run did not finish: {aborted}",
                                      "type": "incomplete"}).text = (
            f"The run was cut short ({aborted}); the checks it did not reach are n/a. "
            f"Verdict: incomplete.")
    ET.indent(suite)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(suite, encoding="unicode") + "\n"
