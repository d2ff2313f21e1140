"""Table 2 as CSV (every number at full precision) and Markdown (rounded, with the settings above it)."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..io import write_text
from .stats import AlgorithmStats, Interval

__all__ = ["CSV_COLUMNS", "table_csv", "table_markdown", "table_rows", "write_tables"]

CSV_COLUMNS = (
    "algorithm",
    "label",
    "runs",
    "stuck",
    "success_rate",
    "nfc_mean",
    "nfc_median",
    "ert",
    "aar_mean_of_ratios",
    "aar_mean_of_ratios_ci_lo",
    "aar_mean_of_ratios_ci_hi",
    "aar_pairs",
    "aar_ratio_of_means",
    "aar_ratio_of_means_ci_lo",
    "aar_ratio_of_means_ci_hi",
    "aar_lower_bound",
    "aar_lower_bound_trials",
    "fitness_median",
    "fitness_q25",
    "fitness_q75",
    "mwu_p_nfc",
    "a12_nfc",
    "mwu_p_fitness",
    "a12_fitness",
)


def _iv(iv: Interval | None) -> tuple[float | None, float | None, float | None, int | None]:
    if iv is None:
        return None, None, None, None
    return iv.estimate, iv.lo, iv.hi, iv.n


def table_rows(stats: Sequence[AlgorithmStats], labels: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """One dict per algorithm with the :data:`CSV_COLUMNS` keys (``None`` where undefined)."""
    out = []
    for s in stats:
        m, mlo, mhi, pairs = _iv(s.aar_mean_of_ratios)
        r, rlo, rhi, _ = _iv(s.aar_ratio_of_means)
        out.append(
            {
                "algorithm": s.algorithm,
                "label": (labels or {}).get(s.algorithm, s.algorithm),
                "runs": s.runs,
                "stuck": s.stuck,
                "success_rate": s.success_rate,
                "nfc_mean": s.nfc_mean,
                "nfc_median": s.nfc_median,
                "ert": s.ert,
                "aar_mean_of_ratios": m,
                "aar_mean_of_ratios_ci_lo": mlo,
                "aar_mean_of_ratios_ci_hi": mhi,
                "aar_pairs": pairs,
                "aar_ratio_of_means": r,
                "aar_ratio_of_means_ci_lo": rlo,
                "aar_ratio_of_means_ci_hi": rhi,
                "aar_lower_bound": s.aar_lower_bound,
                "aar_lower_bound_trials": s.aar_lower_bound_n,
                "fitness_median": s.fitness_median,
                "fitness_q25": s.fitness_q25,
                "fitness_q75": s.fitness_q75,
                "mwu_p_nfc": s.mwu_p_nfc,
                "a12_nfc": s.a12_nfc,
                "mwu_p_fitness": s.mwu_p_fitness,
                "a12_fitness": s.a12_fitness,
            }
        )
    return out


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)  # shortest round-trip text: the CSV is exact
    return str(v)


def table_csv(stats: Sequence[AlgorithmStats], labels: Mapping[str, str] | None = None) -> str:
    """Table 2 as CSV text; empty cells are undefined values; ``inf`` means "never feasible"."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for row in table_rows(stats, labels):
        w.writerow([_csv_cell(row[c]) for c in CSV_COLUMNS])
    return buf.getvalue()


def _g(v: float | int | None, digits: int = 3) -> str:
    if v is None:
        return "—"
    if isinstance(v, int):
        return str(v)
    if v == float("inf"):
        return "∞"
    return f"{v:.{digits}g}"


def _ci(est: float | None, lo: float | None, hi: float | None) -> str:
    if est is None:
        return "—"
    if lo is None or hi is None:
        return _g(est)
    return f"{_g(est)} [{_g(lo)}, {_g(hi)}]"


def _p(p: float | None) -> str:
    if p is None:
        return "—"
    return "<1e-4" if p < 1e-4 else f"{p:.2g}"


def table_markdown(
    stats: Sequence[AlgorithmStats], labels: Mapping[str, str] | None = None, meta: Mapping[str, Any] | None = None
) -> str:
    """Table 2 as Markdown, with a line of settings (VTR, MAX_NFC, trials, baseline, reference) above it."""
    meta = dict(meta or {})
    base, ref = meta.get("baseline", "ga"), meta.get("reference", "oblpso")
    lines = []
    if meta:
        parts = []
        if meta.get("problem") is not None:
            parts.append(f"problem `{meta['problem']}`")
        if meta.get("trials") is not None:
            parts.append(f"{meta['trials']} trials per algorithm")
        if meta.get("max_nfc") is not None:
            parts.append(f"MAX_NFC = {meta['max_nfc']}")
        if meta.get("vtr") is not None:
            s = f"VTR = {meta['vtr']:.6g}"
            if meta.get("f_star") is not None:
                s += f" (f* = {meta['f_star']:.6g})"
            parts.append(s)
        if meta.get("seed") is not None:
            parts.append(f"root seed {meta['seed']}")
        lines += ["Table 2 — " + ", ".join(parts) + ".", ""]
        lines += [
            f"Stuck: VTR not reached within MAX_NFC. NFC over successful runs. AAR = NFC_{base} / NFC_algorithm "
            "(mean of per-trial ratios over trials where both succeeded; ratio of mean NFCs), bootstrap 95 % CI; "
            f"AAR ≥: over trials where the algorithm succeeded, a stuck {base} run counted with the NFC it spent. "
            f"Fitness: best feasible scalar fitness, median [IQR]. p and A12 vs `{ref}` (Mann–Whitney U, two-sided; "
            "A12 < 0.5: fewer evaluations / lower fitness than it).",
            "",
        ]
    head = ["algorithm", "stuck", "success", "mean NFC", "median NFC", "ERT", "AAR (mean of ratios)", "pairs",
            "AAR (ratio of means)", "AAR ≥ (censored)", "final fitness", "p (NFC)", "A12 (NFC)", "p (fitness)",
            "A12 (fitness)"]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|")
    for row in table_rows(stats, labels):
        cells = [
            f"{row['label']} (`{row['algorithm']}`)",
            f"{row['stuck']}/{row['runs']}",
            f"{100 * row['success_rate']:.0f} %",
            _g(row["nfc_mean"], 4),
            _g(row["nfc_median"], 4),
            _g(row["ert"], 4),
            _ci(row["aar_mean_of_ratios"], row["aar_mean_of_ratios_ci_lo"], row["aar_mean_of_ratios_ci_hi"]),
            _g(row["aar_pairs"]),
            _ci(row["aar_ratio_of_means"], row["aar_ratio_of_means_ci_lo"], row["aar_ratio_of_means_ci_hi"]),
            _g(row["aar_lower_bound"]),
            "—" if row["fitness_median"] is None
            else f"{_g(row['fitness_median'], 4)} [{_g(row['fitness_q25'], 4)}, {_g(row['fitness_q75'], 4)}]",
            _p(row["mwu_p_nfc"]),
            _g(row["a12_nfc"], 2),
            _p(row["mwu_p_fitness"]),
            _g(row["a12_fitness"], 2),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_tables(
    out: str | Path,
    stats: Sequence[AlgorithmStats],
    labels: Mapping[str, str] | None = None,
    meta: Mapping[str, Any] | None = None,
) -> str:
    """Write ``out/table2.csv`` and ``out/table2.md`` atomically; returns the Markdown."""
    out = Path(out)
    md = table_markdown(stats, labels, meta)
    write_text(out / "table2.csv", table_csv(stats, labels))
    write_text(out / "table2.md", md)
    return md
