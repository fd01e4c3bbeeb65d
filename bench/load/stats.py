"""Latency percentiles and throughput of a run's requests, by kind, as a table."""

from dataclasses import dataclass

import numpy as np

KINDS = ("page", "submit", "event", "media", "static")
KIND_NAMES = {
    "page": "page loads (GET HTML)",
    "submit": "submissions (consent, start, rated page)",
    "event": "clip reports (play start/end, slider)",
    "media": "media (videos with Range, posters)",
    "static": "static files (CSS, JS)",
}


@dataclass(frozen=True)
class KindStats:
    kind: str
    count: int
    per_s: float
    p50_ms: float
    p95_ms: float
    p99_ms: float
    max_ms: float
    megabytes: float


def by_kind(samples: list, wall_s: float) -> list[KindStats]:
    """One row per kind of request that was made; latencies of answered requests only."""
    rows = []
    for kind in KINDS:
        chosen = [s for s in samples if s.kind == kind]
        if not chosen:
            continue
        ms = np.array([s.latency_s for s in chosen]) * 1000
        p50, p95, p99 = np.percentile(ms, [50, 95, 99])
        rows.append(
            KindStats(
                kind,
                len(chosen),
                len(chosen) / wall_s,
                float(p50),
                float(p95),
                float(p99),
                float(ms.max()),
                sum(s.size_bytes for s in chosen) / 1e6,
            )
        )
    return rows


def table(rows: list[KindStats], wall_s: float) -> str:
    total = sum(r.count for r in rows)
    lines = [
        f"{'requests':<44}{'n':>7}{'/s':>8}{'p50 ms':>9}{'p95 ms':>9}{'p99 ms':>9}"
        f"{'max ms':>9}{'MB':>8}"
    ]
    for r in rows:
        lines.append(
            f"{KIND_NAMES[r.kind]:<44}{r.count:>7}{r.per_s:>8.1f}{r.p50_ms:>9.1f}{r.p95_ms:>9.1f}"
            f"{r.p99_ms:>9.1f}{r.max_ms:>9.1f}{r.megabytes:>8.1f}"
        )
    lines.append(f"{'all':<44}{total:>7}{total / wall_s:>8.1f}")
    return "\n".join(lines)
