// ---- exp and ln ----------------------------------------------------------------------
// WGSL's exp is exp2(x * log2 e) (up to 17 ULP from Rust's f32::exp on llvmpipe) and its log
// is log2(x) * ln 2 (up to 2 ULP). These versions are accurate to about 0.05 ULP before the
// final rounding, so they round like Rust's (nearly correctly rounded) f32::exp / f32::ln in
// the vast majority of cases. Domain: exp on [-87.3, 88.7], ln on positive normal numbers.

// 2^(j/32) split into an f32 head and tail.
var<private> EXP2_HI: array<f32, 32> = array<f32, 32>(0x1.0p+0f, 0x1.059b0ep+0f, 0x1.0b5586p+0f, 0x1.11301ep+0f, 0x1.172b84p+0f, 0x1.1d4874p+0f, 0x1.2387a6p+0f, 0x1.29e9ep+0f, 0x1.306fep+0f, 0x1.371a74p+0f, 0x1.3dea64p+0f, 0x1.44e086p+0f, 0x1.4bfdaep+0f, 0x1.5342b6p+0f, 0x1.5ab07ep+0f, 0x1.6247ecp+0f, 0x1.6a09e6p+0f, 0x1.71f75ep+0f, 0x1.7a1148p+0f, 0x1.82589ap+0f, 0x1.8ace54p+0f, 0x1.93737cp+0f, 0x1.9c4918p+0f, 0x1.a5503cp+0f, 0x1.ae89fap+0f, 0x1.b7f77p+0f, 0x1.c199bep+0f, 0x1.cb720ep+0f, 0x1.d5818ep+0f, 0x1.dfc974p+0f, 0x1.ea4afap+0f, 0x1.f50766p+0f);
var<private> EXP2_LO: array<f32, 32> = array<f32, 32>(0.0, -0x1.9d4f52p-25f, 0x1.9f3122p-25f, -0x1.fdb496p-25f, -0x1.c15742p-27f, -0x1.d2e8cap-25f, 0x1.ceac48p-25f, -0x1.5c0424p-25f, 0x1.4636e2p-25f, -0x1.18aac6p-25f, 0x1.824684p-25f, 0x1.8624b4p-30f, -0x1.593abcp-25f, -0x1.2c561p-25f, -0x1.5bd5ecp-27f, -0x1.f8b55p-25f, 0x1.9fcef4p-26f, 0x1.1d8beep-25f, -0x1.829fdp-25f, -0x1.accc7cp-26f, 0x1.15506ep-27f, -0x1.e64744p-25f, 0x1.51f848p-27f, -0x1.b83b54p-25f, -0x1.a94b14p-26f, -0x1.a09438p-25f, -0x1.3d56b2p-27f, -0x1.8837ccp-27f, -0x1.822dbcp-27f, -0x1.908c94p-25f, 0x1.52486cp-27f, -0x1.246ebp-26f);
// ln 2 / 32 as head (12 significant bits, so k * head is exact for |k| < 4096) and tail.
const LN2_32_HI: f32 = 0x1.62ep-6f;
const LN2_32_LO: f32 = 0x1.0bfbe8p-20f;
const INV_LN2_32: f32 = 0x1.715476p+5f;
// ln 2 as head (16 significant bits, so e * head is exact) and tail.
const LN2_HI: f32 = 0x1.62e4p-1f;
const LN2_LO: f32 = 0x1.7f7d1cp-20f;
const SQRT2: f32 = 0x1.6a09e6p+0f;

fn exp_f32(x: f32) -> f32 {
    if x > 88.72 {
        return bitcast<f32>(0x7f800000u);
    }
    if x < -87.33 {
        return 0.0;
    }
    // x = k ln2/32 + r, |r| <= ln2/64; exp(x) = 2^(k div 32) 2^((k mod 32)/32) e^r.
    let kf = round(x * INV_LN2_32);
    let k = i32(kf);
    let r = (x - kf * LN2_32_HI) - kf * LN2_32_LO;
    // e^r - 1 to 1e-12 on |r| <= 0.0109.
    let p = r + r * r * (0.5 + r * (0x1.555556p-3f + r * 0x1.555556p-5f));
    let j = u32(k & 31);
    let t = EXP2_HI[j];
    let y = t + (t * p + EXP2_LO[j]);
    return ldexp(y, k >> 5u);
}

fn ln_f32(x: f32) -> f32 {
    if !(x > 0.0) {
        return bitcast<f32>(0xff800000u);
    }
    // x = 2^e m with m in [sqrt(1/2), sqrt(2)).
    let b = bitcast<u32>(x);
    var e = i32(b >> 23u) - 127;
    var m = bitcast<f32>((b & 0x007fffffu) | 0x3f800000u);
    if m > SQRT2 {
        m = m * 0.5;
        e = e + 1;
    }
    // ln m = 2 atanh(s), s = f / (2 + f), f = m - 1; 2s = f - s f, so
    // ln m = f - s (f - R) with R = 2s^2/3 + 2s^4/5 + ... (|s| <= 0.172, 5 terms: 1e-10).
    let f = m - 1.0;
    let s = f / (2.0 + f);
    let z = s * s;
    let big_r = z * (0x1.555556p-1f + z * (0x1.99999ap-2f + z * (0x1.24924ap-2f + z * (0x1.c71c72p-3f + z * 0x1.745d18p-3f))));
    let ef = f32(e);
    let lo = ef * LN2_LO - s * (f - big_r);
    if e == 0 {
        return f + lo;
    }
    // e ln2_hi + f with its rounding error carried (Fast2Sum: |e ln2_hi| > |f|).
    let a = ef * LN2_HI;
    let hi = a + f;
    let err = (a - hi) + f;
    return hi + (err + lo);
}

fn ln_acc(x: f32) -> f32 { return ln_f32(x); }
fn exp_acc(x: f32) -> f32 { return exp_f32(x); }
