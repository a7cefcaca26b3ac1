"""The reduced equations for a block of LANES bicycles at once (generated
``reduced_block``, ``reduced_rolling_block``): the scalar functions' own
lines, in a loop over the block's lanes, reading and writing one flat
array S in which row r of lane l is ``S[r * LANES + l]``.

Why this layout: LLVM vectorises a loop across lanes only where it can
prove that the loop's stores do not overlap its loads. With the inputs
and outputs in separate arrays of runtime strides, each of the loop's
some hundred loads and two dozen stores is a pair to check at run time,
far past LLVM's limit, and the loop stays scalar; in one array with the
row stride LANES (a compile-time constant) every offset is a constant and
there is nothing to check. So each operation of the scalar code becomes
one instruction on LANES doubles (AVX-512: 8; two of 4 with AVX2), and
each lane's result is the scalar function's, bit for bit (the same
operations in the same order, under the same fastmath flags).

The rows (BLOCK_* in the generated module): trig (TRIG_NAMES), wi (the
independent speeds), loads (LOAD_NAMES), par (PARAMETER_NAMES), out (the
larger of the two functions' outputs).
"""

from __future__ import annotations

import re

LANES = 8
ARRAYS = ("trig", "wi", "loads", "par", "out")


def layout(sizes):
    """{array: first row} and the total rows, sizes: {array: rows}, in
    ARRAYS' order."""
    first, row = {}, 0
    for name in ARRAYS:
        first[name] = row
        row += sizes[name]
    return first, row


def constants(sizes):
    """The generated module's BLOCK_* lines."""
    first, rows = layout(sizes)
    lines = [f"BLOCK_LANES = {LANES}"]
    lines += [f"BLOCK_{name.upper()} = {first[name]}" for name in ARRAYS]
    lines.append(f"BLOCK_ROWS = {rows}")
    return lines


def out_rows(funcs):
    """The out rows the emitted functions write (the larger count)."""
    most = 0
    for lines in funcs:
        for line in lines:
            for m in re.finditer(r"\bout\[(\d+)\]", line):
                most = max(most, int(m.group(1)) + 1)
    return most


def lanes(lines, name, doc, sizes):
    """The emitted scalar function lines (decorator, def, docstring, body)
    as the block function name(S)."""
    first, _ = layout(sizes)
    decorator = next(line for line in lines if line.startswith("@njit"))
    start = next(i for i, line in enumerate(lines) if line.startswith("def "))
    body = lines[start + 2:]                 # after the def and its one-line docstring
    assert lines[start + 1].strip().startswith('"""') and lines[start + 1].strip().endswith('"""')

    def row(m):
        return f"S[{first[m.group(1)] + int(m.group(2))} * BLOCK_LANES + l]"
    pattern = re.compile(r"\b(" + "|".join(ARRAYS) + r")\[(\d+)\]")
    out = ["", "", decorator, f"def {name}(S):", f'    """{doc}"""',
           "    for l in range(BLOCK_LANES):"]
    for line in body:
        if line.strip():
            out.append("    " + pattern.sub(row, line))
    return out
