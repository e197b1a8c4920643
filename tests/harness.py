"""A C program that calls every function of a generated folder on inputs from stdin, for the
sanitizer tests (test_c_code.py): every array a heap block of exactly its size."""

from __future__ import annotations

import numpy as np


def harness_source(manifest: dict) -> str:
    """A C program that calls every generated function on inputs read from stdin and
    prints the return codes and outputs; every array is a heap block of exactly the
    size the manifest gives, so a sanitizer sees any access out of bounds.

    Input: the number of calls, then per call each function's inputs in manifest order.
    Output: per call and function, the return code and then the outputs, one per line."""
    name = manifest["name"]
    lines = [
        "#include <stdio.h>", "#include <stdlib.h>", f'#include "{name}.h"', "",
        "static double *block(int n) { return (double *)malloc((size_t)n * sizeof(double)); }",
        "static int read_into(double *x, int n) {",
        "  int k;", "  for (k = 0; k < n; ++k) if (scanf(\"%lf\", &x[k]) != 1) return 0;", "  return 1;", "}",
        "int main(void) {", "  int calls, c, k;", "  if (scanf(\"%d\", &calls) != 1) return 2;",
        "  for (c = 0; c < calls; ++c) {",
    ]
    for entry in manifest["functions"].values():
        args, frees = [], []
        lines.append("    {")
        for a in entry["arguments"]:
            var = f"{a['direction']}_{a['name']}"
            if a["shape"] == []:
                lines.append(f"      double {var};")
                lines.append(f"      if (scanf(\"%lf\", &{var}) != 1) return 2;")
                args.append(var)
                continue
            size = 1
            for d in a["shape"]:
                size *= d
            lines.append(f"      double *{var} = block({size});")
            if a["direction"] == "in":
                lines.append(f"      if (!read_into({var}, {size})) return 2;")
            args.append(var)
            frees.append((var, size, a["direction"]))
        lines.append(f"      int rc = {entry['symbol']}({', '.join(args)});")
        lines.append('      printf("%d\\n", rc);')
        for var, size, direction in frees:
            if direction == "out":
                lines.append(f'      for (k = 0; k < {size}; ++k) printf("%.17g\\n", {var}[k]);')
        for var, _, _ in frees:
            lines.append(f"      free({var});")
        lines.append("    }")
    lines += ["  }", "  return 0;", "}", ""]
    return "\n".join(lines)


def harness_input(manifest: dict, calls: list[dict[str, np.ndarray]]) -> str:
    """stdin for :func:`harness_source`: ``calls`` maps each input name to its value."""
    words = [str(len(calls))]
    for values in calls:
        for entry in manifest["functions"].values():
            for a in entry["arguments"]:
                if a["direction"] == "in":
                    words.extend(repr(float(v)) for v in np.ravel(values[a["name"]], order="F"))
    return " ".join(words) + "\n"


def parse_harness_output(manifest: dict, text: str, calls: int) -> list[dict[str, tuple[int, list[np.ndarray]]]]:
    """The harness's printout as, per call, ``{key: (rc, outputs)}``."""
    numbers = iter(text.split())
    results = []
    for _ in range(calls):
        per_call = {}
        for key, entry in manifest["functions"].items():
            rc = int(next(numbers))
            outputs = []
            for a in entry["arguments"]:
                if a["direction"] == "out":
                    size = int(np.prod(a["shape"]))
                    flat = np.array([float(next(numbers)) for _ in range(size)])
                    outputs.append(flat.reshape(a["shape"], order="F"))
            per_call[key] = (rc, outputs)
        results.append(per_call)
    return results
