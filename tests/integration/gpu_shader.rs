//! The WGSL kernel parses and validates with naga (no adapter needed), and every buffer
//! struct has the same size and member offsets in WGSL as its `#[repr(C)]` Rust twin.

use swarmfield::tune::gpu::layout::{member_offsets, struct_sizes};
use swarmfield::tune::gpu::SHADER_SOURCE;

fn module() -> naga::Module {
    naga::front::wgsl::parse_str(SHADER_SOURCE)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(SHADER_SOURCE)))
}

#[test]
fn wgsl_parses_and_validates() {
    let m = module();
    let mut v = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::default(),
    );
    v.validate(&m)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(SHADER_SOURCE)));
    let ep: Vec<_> = m
        .entry_points
        .iter()
        .map(|e| (e.name.as_str(), e.stage, e.workgroup_size))
        .collect();
    assert_eq!(
        ep,
        vec![(
            "step_chunk",
            naga::ShaderStage::Compute,
            [swarmfield::tune::gpu::layout::WORKGROUP_SIZE, 1, 1]
        )]
    );
}

/// (size, members) of a named WGSL struct.
fn wgsl_struct(m: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    for (_, t) in m.types.iter() {
        if t.name.as_deref() == Some(name) {
            if let naga::TypeInner::Struct { members, span } = &t.inner {
                return (
                    *span,
                    members
                        .iter()
                        .map(|mb| (mb.name.clone().unwrap_or_default(), mb.offset))
                        .collect(),
                );
            }
        }
    }
    panic!("struct {name} not in shaders/episode.wgsl");
}

#[test]
fn buffer_structs_match_rust_layout() {
    let m = module();
    for (name, size) in struct_sizes() {
        let (span, _) = wgsl_struct(&m, name);
        assert_eq!(
            span as usize, size,
            "size of {name}: WGSL {span}, Rust {size}"
        );
    }
    let rust = member_offsets();
    let mut names: Vec<&str> = rust.iter().map(|r| r.0).collect();
    names.dedup();
    for name in names {
        let (_, wgsl) = wgsl_struct(&m, name);
        let ours: Vec<(String, u32)> = rust
            .iter()
            .filter(|r| r.0 == name)
            .map(|r| (r.1.to_string(), r.2 as u32))
            .collect();
        assert_eq!(
            wgsl, ours,
            "members of {name} (name, offset): WGSL left, Rust right"
        );
    }
}

#[test]
fn no_vec3_in_the_shader() {
    // vec3 has 16-byte alignment in WGSL and 12 in a Rust [f32; 3]: a classic layout bug.
    assert!(!SHADER_SOURCE.contains("vec3<f32>") && !SHADER_SOURCE.contains("vec3f"));
}
