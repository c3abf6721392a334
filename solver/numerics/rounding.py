"""Exact control of rounding where the compiler's choices would otherwise depend on the code
around: ``rounded(x)`` and ``fused(a, b, c)``.

The pair loops allow fused multiply-adds (rates.PAIR_MATH): LLVM contracts a product and the sum it
feeds into one fma when both sit in one basic block, and which product it fuses depends on the
code around them. When the loop is compiled with its options as constants (rates.pair_pass), the
branches of the options that are off disappear and blocks merge, so a product that used to be
rounded before a later block added to it (a pair's pressure force before the viscous term joins
it) could become the fused operand instead: a different rounding in about one pair in a few
million, enough to make a run differ bitwise from the loop with run-time flags. ``rounded`` marks
those values: an empty inline-assembly statement that passes the register through, opaque to the
optimiser (and, marked as having side effects, never hoisted out of the loop), so they stay rounded
exactly where they were. ``fused(a, b, c)`` is fma(a, b, c) (one rounding) spelled out, for a sum
whose product became loop-invariant in a specialised loop (a constant h): hoisted out of the loop,
the product would be rounded on its own instead of fused into the pair's sum.
"""
import platform

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

# the register class of a float64 in the target's assembly constraints
_REGISTER = {"x86_64": "x", "AMD64": "x", "aarch64": "w", "arm64": "w", "ppc64le": "f"}.get(
    platform.machine(), "r")


@intrinsic
def rounded(typingctx, x):
    """The float64 ``x``, unchanged, as a value the compiler cannot look through."""
    if x != types.float64:
        return None

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()])
        return builder.asm(fnty, "", f"={_REGISTER},0", args, side_effect=True)

    return types.float64(types.float64), codegen


@intrinsic
def fused(typingctx, a, b, c):
    """a * b + c with one rounding (LLVM's fma intrinsic)."""
    if not (a == b == c == types.float64):
        return None

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        fma = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fma, args)

    return types.float64(types.float64, types.float64, types.float64), codegen
