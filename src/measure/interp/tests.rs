use super::value::Value;
use super::*;

fn module(src: &str) -> naga::Module {
    let full = format!("#version 450\nlayout(local_size_x = 1) in;\n{src}\nvoid main() {{}}\n");
    naga::front::glsl::Frontend::default()
        .parse(
            &naga::front::glsl::Options::from(naga::ShaderStage::Compute),
            &full,
        )
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(&full)))
}

fn call_f(src: &str, name: &str, p: [f64; 3]) -> f64 {
    let m = module(src);
    let it = Interpreter::new(&m, &|n| (n == "iTime").then(|| Value::f(2.0))).unwrap();
    let f = it.function(name).unwrap();
    it.call(f, vec![Value::vec3(p)])
        .unwrap()
        .unwrap()
        .as_f64()
        .unwrap()
}

#[test]
fn sphere_distance_is_exact_in_f64() {
    let d = call_f(
        "float map(vec3 p) { return length(p) - 1.0; }",
        "map",
        [1.0, 2.0, 3.0],
    );
    assert_eq!(d, 14f64.sqrt() - 1.0);
}

#[test]
fn f32_constants_keep_their_f32_value() {
    let d = call_f(
        "float map(vec3 p) { return p.x * 0.1; }",
        "map",
        [1.0, 0.0, 0.0],
    );
    assert_eq!(d, 0.1f32 as f64);
}

#[test]
fn loops_inout_structs_globals_and_uniforms() {
    let src = "
        layout(set = 0, binding = 0, std140) uniform U { float iTime; };
        struct Hit { float d; int id; };
        float gAcc;
        void bump(inout float x, float by) { x += by; }
        Hit hit(vec3 p) { Hit h; h.d = p.y; h.id = 3; return h; }
        float map(vec3 p) {
            float s = 0.0;
            for (int i = 0; i < 4; i++) { bump(s, float(i)); if (i == 2) continue; gAcc += 1.0; }
            int k = 0;
            while (true) { k++; if (k > 5) break; }
            mat2 r = mat2(0.0, 1.0, -1.0, 0.0);
            vec2 q = r * p.xz;
            float arr[3] = float[3](1.0, 2.0, 4.0);
            Hit h = hit(p);
            return s + gAcc * 10.0 + float(k) * 100.0 + q.x * 1000.0 + arr[h.id - 1]
                + iTime * 1e4 + float((7 >> 1) & 3) * 1e5;
        }";
    // s = 0+1+2+3 = 6, gAcc = 3, k = 6, q = r*(x,z) = (-z, x) -> q.x = -3, arr[2] = 4.
    let d = call_f(src, "map", [1.0, 2.0, 3.0]);
    assert_eq!(d, 6.0 + 30.0 + 600.0 - 3000.0 + 4.0 + 2e4 + 3e5);
}

#[test]
fn builtins_match_their_definitions() {
    let src = "float map(vec3 p) {
        return mod(-1.5, 1.0) + 10.0 * smoothstep(0.0, 2.0, p.x) + 100.0 * clamp(p.y, 0.0, 1.0)
            + 1000.0 * step(0.5, p.z) + 1e4 * mix(1.0, 3.0, 0.25) + 1e5 * float(min(3, 2));
    }";
    let d = call_f(src, "map", [1.0, 2.0, 3.0]);
    assert!(
        (d - (0.5 + 5.0 + 100.0 + 1000.0 + 1.5e4 + 2e5)).abs() < 1e-9,
        "{d}"
    );
}

#[test]
fn textures_are_reported_as_unsupported() {
    let src = "layout(set = 0, binding = 1) uniform texture2D t;
        layout(set = 0, binding = 2) uniform sampler s;
        float map(vec3 p) { return textureLod(sampler2D(t, s), p.xy, 0.0).x; }";
    let m = module(src);
    let it = Interpreter::new(&m, &|_| None).unwrap();
    let f = it.function("map").unwrap();
    let e = it.call(f, vec![Value::vec3([0.0; 3])]).unwrap_err();
    assert_eq!(e.kind, InterpErrorKind::Unsupported, "{e}");
    assert!(e.message.contains("texture"), "{e}");
}

#[test]
fn endless_loops_stop_at_the_limit() {
    let src = "float map(vec3 p) { float s = 0.0; while (p.x > 0.0) { s += 1.0; } return s; }";
    let m = module(src);
    let it = Interpreter::new(&m, &|_| None).unwrap();
    let f = it.function("map").unwrap();
    let e = it.call(f, vec![Value::vec3([1.0, 0.0, 0.0])]).unwrap_err();
    assert_eq!(e.kind, InterpErrorKind::Limit);
}
