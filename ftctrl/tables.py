"""Plain-text and Markdown tables for the CLI and the reports, and the results table of a run
(:func:`run_table`: ``ftctrl run`` prints it, recordings show it)."""

from __future__ import annotations


def fmt(v, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
            return f"{v:.{digits - 1}e}"
        return f"{v:.{digits}g}"
    return str(v)


def text_table(headers: list[str], rows: list[list]) -> str:
    cells = [[fmt(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    line = "  ".join(h.ljust(w) for h, w in zip(headers, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in cells]
    return "\n".join(out)


def _md_cell(text: str) -> str:
    """A Markdown table cell with ``|`` escaped: in headers too, or the header has more cells
    than the divider and the table does not render."""
    return text.replace("|", "\\|")


def markdown_table(headers: list[str], rows: list[list]) -> str:
    out = ["| " + " | ".join(_md_cell(str(h)) for h in headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    out += ["| " + " | ".join(_md_cell(fmt(c)) for c in r) + " |" for r in rows]
    return "\n".join(out)


RUN_TABLE_LEGEND = (
    "settle[s]: settling time (|x|, |y|, |theta| within the tolerance to the end; 'never settled': still outside at "
    "the end); bound[s]: fixed-time bound T1 + T_z0; |z12|@T1: max(|z1|, |z2|) just after T1; peak|u0| [m/s], "
    "peak|u1| [1/s]: max |u|; energy: integral of u0^2 + u1^2 dt (mixed units); x_f, y_f [m], theta_f [rad]: final "
    "pose; -: none (a failed run, or no bound)"
)


TRACTION_LEGEND = ("; traction F, traction M: peak |chassis force| / (mu N) and |yaw torque| / (mu N L/2) the disturbance "
                   "wrench or raw forces asked of the wheels (N: their normal load)")


def _settle_cell(r):
    st = r.metrics.get("settling_time")
    return "never settled" if st is None and r.status == "ok" else st


def run_table(runs, markdown: bool = False) -> str:
    """The results of ``ftctrl run``, one row per plant, with a one-line legend."""
    rows = []
    for r in runs:
        m = r.metrics
        f = r.trajectory.final
        rows.append(
            [
                r.plant,
                r.trajectory.controller,
                r.status,
                _settle_cell(r),
                m.get("fixed_time_bound"),
                m.get("z12_at_T1"),
                m.get("peak_u0"),
                m.get("peak_u1"),
                m.get("energy"),
                f["x"],
                f["y"],
                f["theta"],
            ]
        )
    headers = ["plant", "controller", "status", "settle[s]", "bound[s]", "|z12|@T1"]
    headers += ["peak|u0|", "peak|u1|", "energy", "x_f", "y_f", "theta_f"]
    legend = RUN_TABLE_LEGEND
    if any("traction_force_ratio" in r.metrics for r in runs):  # a run with forces: what they ask of the wheels
        headers += ["traction F", "traction M"]
        for row, r in zip(rows, runs):
            row += [r.metrics.get("traction_force_ratio"), r.metrics.get("traction_torque_ratio")]
        legend += TRACTION_LEGEND
    table = (markdown_table if markdown else text_table)(headers, rows)
    return table + ("\n\n" if markdown else "\n") + legend
