// Pose arithmetic shared by the tool kernels (bodies.wgsl, tool_lists.wgsl): glam's products
// with every product guarded by `one`, so that the device rounds them exactly as the CPU.

// cross3 with each product multiplied by `one` (1, read from a buffer): a driver that fuses a
// product into the difference (an FMA, which SPIR-V allows) then rounds it exactly as the CPU.
fn cross_exact(a: vec3<f64>, b: vec3<f64>, one: f64) -> vec3<f64> {
    return vec3<f64>(
        (a.y * b.z) * one - (b.y * a.z) * one,
        (a.z * b.x) * one - (b.z * a.x) * one,
        (a.x * b.y) * one - (b.x * a.y) * one,
    );
}

// a·b with each product multiplied by `one` (see `cross_exact`).
fn dot_exact(a: vec3<f64>, b: vec3<f64>, one: f64) -> f64 {
    return (a.x * b.x) * one + (a.y * b.y) * one + (a.z * b.z) * one;
}

// glam's DQuat * DVec3 (`mul_vec3`): v (w² − b·b) + b (2 v·b) + (b × v)(2 w), every product
// guarded by `one` (see `cross_exact`).
fn quat_rotate(q: vec4<f64>, v: vec3<f64>, one: f64) -> vec3<f64> {
    let w = q.w;
    let b = q.xyz;
    let b2 = dot_exact(b, b, one);
    let s1 = (w * w) * one - b2;
    let s2 = dot_exact(v, b, one) * 2.0lf;
    let s3 = w * 2.0lf;
    return (v * s1) * one + (b * s2) * one + (cross_exact(b, v, one) * s3) * one;
}

