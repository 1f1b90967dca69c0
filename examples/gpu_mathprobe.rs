// Scratch: ULP distance of WGSL log/exp on the adapter vs Rust f32 ln/exp.
use wgpu::util::DeviceExt;
const SRC: &str = r#"
@group(0) @binding(0) var<storage, read> inp: array<f32>;
@group(0) @binding(1) var<storage, read_write> out: array<f32>;
@group(0) @binding(2) var<uniform> mode: vec4<u32>;
INCLUDE
@compute @workgroup_size(64) fn main(@builtin(global_invocation_id) g: vec3<u32>) {
  let i = g.x; if i >= arrayLength(&inp) { return; }
  let x = inp[i];
  switch mode.x { case 0u: { out[i] = log(x); } case 1u: { out[i] = exp(x); } case 2u: { out[i] = ln_acc(x); } case 3u: { out[i] = exp_acc(x); } case 4u: {out[i] = sqrt(x);} case 5u: {out[i] = 1.0 / x;} default: {} }
}
"#;
fn ulp(a: f32, b: f32) -> i64 { (a.to_bits() as i32 as i64 - b.to_bits() as i32 as i64).abs() }
fn main() {
    let extra = std::fs::read_to_string("examples/mathfns.wgsl").unwrap_or_default();
    let src = SRC.replace("INCLUDE", &extra);
    let ctx = swarmfield::tune::gpu::context::GpuContext::open(None).unwrap();
    let d = &ctx.device;
    let n = 1 << 20;
    let mut rng = 12345u64;
    let mut next = || { rng ^= rng << 13; rng ^= rng >> 7; rng ^= rng << 17; (rng >> 11) as f64 / (1u64 << 53) as f64 };
    let logs: Vec<f32> = (0..n).map(|i| if i % 2 == 0 { (1e-4 + next() * 0.2) as f32 } else { (3.0 + next() * 2.0) as f32 }).collect();
    let exps: Vec<f32> = (0..n).map(|_| (-20.0 + next() * 34.0) as f32).collect();
    let sqs: Vec<f32> = (0..n).map(|_| (next() * 50.0) as f32).collect();
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor { label: None, source: wgpu::ShaderSource::Wgsl(src.into()) });
    let pipe = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor { label: None, layout: None, module: &module, entry_point: Some("main"), compilation_options: Default::default(), cache: None });
    let run = |mode: u32, x: &[f32]| -> Vec<f32> {
        let ib = d.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: bytemuck::cast_slice(x), usage: wgpu::BufferUsages::STORAGE });
        let ob = d.create_buffer(&wgpu::BufferDescriptor { label: None, size: (x.len() * 4) as u64, usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC, mapped_at_creation: false });
        let rb = d.create_buffer(&wgpu::BufferDescriptor { label: None, size: (x.len() * 4) as u64, usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST, mapped_at_creation: false });
        let mb = d.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: None, contents: bytemuck::cast_slice(&[mode, 0, 0, 0]), usage: wgpu::BufferUsages::UNIFORM });
        let bg = d.create_bind_group(&wgpu::BindGroupDescriptor { label: None, layout: &pipe.get_bind_group_layout(0), entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: ib.as_entire_binding() }, wgpu::BindGroupEntry { binding: 1, resource: ob.as_entire_binding() }, wgpu::BindGroupEntry { binding: 2, resource: mb.as_entire_binding() }] });
        let mut e = d.create_command_encoder(&Default::default());
        { let mut p = e.begin_compute_pass(&Default::default()); p.set_pipeline(&pipe); p.set_bind_group(0, &bg, &[]); p.dispatch_workgroups((x.len() as u32).div_ceil(64), 1, 1); }
        e.copy_buffer_to_buffer(&ob, 0, &rb, 0, None);
        ctx.queue.submit([e.finish()]);
        rb.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        d.poll(wgpu::PollType::wait_indefinitely()).unwrap();
        let v = bytemuck::cast_slice::<u8, f32>(&rb.get_mapped_range(..).unwrap()).to_vec(); v
    };
    let stat = |name: &str, got: Vec<f32>, x: &[f32], f: fn(f32) -> f32| {
        let mut h = [0usize; 5]; let mut mx = 0;
        for (g, &xi) in got.iter().zip(x) { let u = ulp(*g, f(xi)); mx = mx.max(u); h[(u as usize).min(4)] += 1; }
        println!("{name}: ulp hist 0..4+ {:?}, max {mx}", h);
    };
    stat("log", run(0, &logs), &logs, f32::ln);
    stat("exp", run(1, &exps), &exps, f32::exp);
    if !extra.is_empty() { stat("ln_acc", run(2, &logs), &logs, f32::ln); stat("exp_acc", run(3, &exps), &exps, f32::exp); }
    stat("sqrt", run(4, &sqs), &sqs, f32::sqrt);
    stat("recip", run(5, &logs), &logs, |x| 1.0 / x);
}
