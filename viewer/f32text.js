// The text map.csv gives an f32, in JavaScript: the page lists rows as map.csv writes them.

/**
 * An f32 as Rust's `Display` writes it (as map.csv does): the fewest significant digits
 * that read back as the same f32 (a decimal inside its rounding interval, whose ends count
 * when the mantissa is even), the closest of those (of two equally close, the larger in
 * magnitude), laid out without exponent. Decided in exact integer arithmetic (BigInt).
 */
export function f32text(x) {
  if (Number.isNaN(x)) return 'NaN';
  if (x === Infinity) return 'inf';
  if (x === -Infinity) return '-inf';
  if (x === 0) return Object.is(x, -0) ? '-0' : '0';
  const view = new DataView(new ArrayBuffer(4));
  view.setFloat32(0, Math.abs(x));
  const bits = view.getUint32(0);
  const field = bits >>> 23;
  // |x| = m × 2^e exactly.
  const m = field === 0 ? bits & 0x7fffff : (bits & 0x7fffff) | 0x800000;
  const e = field === 0 ? -149 : field - 150;
  // The rounding interval: half an ulp above, half the lower ulp below (a quarter above a
  // power of two).
  const narrowBelow = m === 0x800000 && field > 1;
  const even = m % 2 === 0;
  let digits = null;
  let exp = 0;
  for (let p = 1; p <= 9 && digits === null; p++) {
    const [mant, e10s] = Math.abs(x).toExponential(p - 1).split('e');
    const c0 = Number(mant.replace('.', ''));
    const k = Number(e10s) - (p - 1);
    // Every figure times 10^A × 2^B, whole numbers all: the decimal c × 10^k, |x| and a
    // quarter of the ulp.
    const A = BigInt(Math.max(0, -k));
    const B = BigInt(Math.max(0, 2 - e));
    const y = BigInt(m) * 10n ** A * 2n ** (BigInt(e) + B);
    const quarter = 10n ** A * 2n ** (BigInt(e - 2) + B);
    const above = 2n * quarter;
    const below = narrowBelow ? quarter : above;
    let best = null;
    let bestDist = null;
    for (const c of [c0 - 1, c0, c0 + 1]) {
      if (c <= 0) continue;
      const xv = BigInt(c) * 10n ** (BigInt(k) + A) * 2n ** B;
      const d = xv - y;
      const dist = d < 0n ? -d : d;
      const bound = d < 0n ? below : above;
      if (dist > bound || (dist === bound && !even)) continue;
      if (bestDist === null || dist <= bestDist) {
        best = c;
        bestDist = dist;
      }
    }
    if (best !== null) {
      digits = String(best);
      exp = k + digits.length;
    }
  }
  digits = digits.replace(/0+$/, '');
  let s;
  if (exp <= 0) s = `0.${'0'.repeat(-exp)}${digits}`;
  else if (exp < digits.length) s = `${digits.slice(0, exp)}.${digits.slice(exp)}`;
  else s = digits + '0'.repeat(exp - digits.length);
  return x < 0 ? `-${s}` : s;
}
