"""Reassociation of sums for a shorter critical path (a pass over an SX Function's algorithm).

The generated functions are short straight-line programs whose time on a modern core is set less
by their number of operations than by their longest chain of dependent ones: a kinematic chain
rotates the same vectors joint after joint. gcc keeps the association of every sum as written
(reassociating floating point needs -ffast-math), so the order in which CasADi's graph adds the
terms of a sum is the order the processor waits in. ``reassociate`` rebuilds every sum of the
graph (nested additions, subtractions and negations that nothing else uses) from its terms in
the order their operands become ready: the two earliest-ready terms first, like a Huffman
code over ready times. A product term is fused into the addition that consumes it (gcc contracts
``c + a*b`` into one fused multiply-add under -march=native), so a late product costs one step
after its operands, not two.

The rebuilt graph has the same operations (the same additions, subtractions, multiplications and
negations, in another association), so every operation count is unchanged or smaller; results
differ from the original association by rounding only.

Where it is used (casadi_functions.REASSOCIATED): forward dynamics, whose triangular solves make
long dependent sums, and M. `python bench/emitted.py` measures every function with and without
the pass (paired native samples): forward dynamics 8-18 % faster on panda, ur5, sawyer and a
7-joint chain, 1-2 % on the 2- and 20-joint ones; M 5-12 % faster on panda, sawyer and the 7-
and 20-joint chains, 2 % on the 2-joint one, 1 % slower on ur5 (within the noise of the
measurement). The others were mixed (C and Jdot 0-4 % slower almost everywhere, G 9 % slower
on sawyer), so they keep CasADi's association.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from typing import Any

import casadi as ca

# Cycles from operands to result on a current x86 core (an estimate; only the order matters).
_LATENCY = {ca.OP_INPUT: 5, ca.OP_CONST: 0, ca.OP_ADD: 4, ca.OP_SUB: 4, ca.OP_MUL: 4, ca.OP_NEG: 1,
            ca.OP_SQ: 4, ca.OP_TWICE: 4, ca.OP_SIN: 40, ca.OP_COS: 40, ca.OP_SQRT: 18, ca.OP_DIV: 14}
_OTHER = 20
_SUM = (ca.OP_ADD, ca.OP_SUB, ca.OP_NEG)


@dataclass
class _Graph:
    """An SX Function's algorithm as nodes, one per instruction result."""

    ops: list[int]                           # CasADi operation codes
    args: list[tuple[int, ...]]              # operand nodes (none for inputs and constants)
    values: list[Any]                        # (input, element) of an input, a constant's value
    outputs: list[tuple[int, int, int]]      # (output, nonzero, node)
    uses: list[int]                          # how many operations read each node


def _graph(f: ca.Function) -> _Graph:
    ops: list[int] = []
    args: list[tuple[int, ...]] = []
    values: list[Any] = []
    outputs: list[tuple[int, int, int]] = []
    slot: dict[int, int] = {}                # work-vector slot -> the node it holds now
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op == ca.OP_OUTPUT:
            out, nz = f.instruction_output(k)
            outputs.append((out, nz, slot[f.instruction_input(k)[0]]))
            continue
        ops.append(op)
        if op == ca.OP_INPUT:
            args.append(())
            values.append(tuple(f.instruction_input(k)))
        else:
            args.append(tuple(slot[w] for w in f.instruction_input(k)))
            values.append(f.instruction_constant(k) if op == ca.OP_CONST else None)
        slot[f.instruction_output(k)[0]] = len(ops) - 1
    uses = [0] * len(ops)
    for operands in args:
        for a in operands:
            uses[a] += 1
    return _Graph(ops, args, values, outputs, uses)


# SX.binary(op, a, b) builds the same node as a + b, a * b, ... (the same simplifications),
# about eight times faster from Python: the operators first dispatch through SWIG's overloads.
_binary = ca.SX.binary


def reassociate(f: ca.Function) -> ca.Function:
    """``f`` (an SX Function) with every sum reassociated for the shortest critical path."""
    if not f.is_a("SXFunction"):
        return f
    g = _graph(f)
    ops, args, outputs = g.ops, g.args, g.outputs
    uses = list(g.uses)
    for _, _, node in outputs:
        uses[node] += 2                      # an output is never absorbed into another sum
    inputs = [f.sx_in(i) for i in range(f.n_in())]

    absorbed = [False] * len(ops)            # a sum only its (single) parent sum reads
    for node, op in enumerate(ops):
        if op in _SUM:
            for a in args[node]:
                if ops[a] in _SUM and uses[a] == 1:
                    absorbed[a] = True

    built: list[Any] = [None] * len(ops)
    ready = [0.0] * len(ops)

    def terms(node: int, sign: int, out: list[tuple[int, int]]) -> None:
        op, a = ops[node], args[node]
        if op == ca.OP_NEG:
            parts = [(a[0], -sign)]
        elif op == ca.OP_ADD:
            parts = [(a[0], sign), (a[1], sign)]
        else:
            parts = [(a[0], sign), (a[1], -sign)]
        for child, s in parts:
            if absorbed[child]:
                terms(child, s, out)
            else:
                out.append((child, s))

    def rebuild_sum(node: int) -> tuple[Any, float]:
        collected: list[tuple[int, int]] = []
        terms(node, 1, collected)
        heap = []
        for seq, (t, s) in enumerate(collected):
            if ops[t] == ca.OP_MUL and uses[t] == 1:   # fusable: kept as its two factors
                x, y = args[t]
                heap.append((max(ready[x], ready[y]), seq, s, (built[x], built[y])))
            else:
                heap.append((ready[t], seq, s, built[t]))
        heapq.heapify(heap)
        seq = len(heap)

        def value(item: tuple) -> tuple[Any, float]:
            key, _, _, payload = item
            if isinstance(payload, tuple):
                return _binary(ca.OP_MUL, payload[0], payload[1]), key + _LATENCY[ca.OP_MUL]
            return payload, key

        while len(heap) > 1:
            first, second = heapq.heappop(heap), heapq.heappop(heap)
            # the one that is a plain value (or the earlier product, multiplied alone) is the
            # accumulator; the other enters the addition, fused when it is a product
            if isinstance(first[3], tuple) and not isinstance(second[3], tuple):
                first, second = second, first
            acc, at = value(first)
            other = second[3]
            term = _binary(ca.OP_MUL, other[0], other[1]) if isinstance(other, tuple) else other
            when = max(at, second[0]) + _LATENCY[ca.OP_ADD]
            # the fused product is written first: gcc fuses the product computed first into
            # the addition (CasADi emits an operation's first operand first), and an
            # opposite sign is carried to the enclosing sum rather than spent on a negation
            if first[2] == second[2]:
                expr, sign = _binary(ca.OP_ADD, term, acc), first[2]
            elif second[2] > 0 or any(item[2] > 0 for item in heap):
                expr, sign = _binary(ca.OP_SUB, term, acc), second[2]
            else:                                   # the last positive term: keep it positive
                expr, sign = _binary(ca.OP_SUB, acc, term), 1
            heapq.heappush(heap, (when, seq, sign, expr))
            seq += 1
        expr, when = value(heap[0])
        if heap[0][2] < 0:
            expr, when = ca.SX.unary(ca.OP_NEG, expr), when + _LATENCY[ca.OP_NEG]
        return expr, when

    for node, op in enumerate(ops):
        if absorbed[node]:
            continue
        a = args[node]
        if op == ca.OP_INPUT:
            i, nz = g.values[node]
            built[node], ready[node] = inputs[i].nz[nz], _LATENCY[op]
        elif op == ca.OP_CONST:
            built[node], ready[node] = ca.SX(g.values[node]), 0.0
        elif op in _SUM:
            built[node], ready[node] = rebuild_sum(node)
        else:
            operands = [built[i] for i in a]
            built[node] = _binary(op, *operands) if len(a) == 2 else ca.SX.unary(op, operands[0])
            ready[node] = max((ready[i] for i in a), default=0.0) + _LATENCY.get(op, _OTHER)

    results = []
    for i in range(f.n_out()):
        sp = f.sparsity_out(i)
        nz = [ca.SX(0)] * sp.nnz()
        for out, k, node in outputs:
            if out == i:
                nz[k] = built[node]
        results.append(ca.SX(sp, ca.vertcat(*nz)) if nz else ca.SX(sp))
    return ca.Function(f.name(), inputs, results, f.name_in(), f.name_out(), {"cse": True})


def critical_path(f: ca.Function) -> float:
    """The longest chain of dependent operations of an SX Function, in the cycles of the model
    above (an addition consuming a product nothing else uses counts as one fused step)."""
    g = _graph(f)
    ops, args, uses = g.ops, g.args, g.uses
    ready = [0.0] * len(ops)
    for node, op in enumerate(ops):
        a = args[node]
        fused = [j for j, x in enumerate(a) if op in (ca.OP_ADD, ca.OP_SUB)
                 and ops[x] == ca.OP_MUL and uses[x] == 1]
        if fused:                 # gcc fuses the product computed first: the first operand's
            product, other = a[fused[0]], a[1 - fused[0]]
            ready[node] = max(ready[other], *(ready[x] for x in args[product])) + _LATENCY[ca.OP_ADD]
        else:
            ready[node] = max((ready[x] for x in a), default=0.0) + _LATENCY.get(op, _OTHER)
    return max((ready[node] for _, _, node in g.outputs), default=0.0)
