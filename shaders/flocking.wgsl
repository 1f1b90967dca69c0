// ---- control/flocking.rs --------------------------------------------------------------
// Twin of src/control/flocking.rs (Olfati-Saber's flocking, Algorithm 3, 2006), reading the
// law's constants from params.fl_* (FlockingParams::of).

// (-1)^k / (2k + 1)! for k = 11 down to 1 (flocking.rs: sin_quarter_turn's C), as f32.
var<private> SIN_QUARTER: array<f32, 11> = array<f32, 11>(-0x1.761b42p-75f, 0x1.71b8fp-66f, -0x1.2f49b4p-57f, 0x1.952c78p-49f, -0x1.ae7f3ep-41f, 0x1.612462p-33f, -0x1.ae6456p-26f, 0x1.71de3ap-19f, -0x1.a01a02p-13f, 0x1.111112p-7f, -0x1.555556p-3f);

struct SigmaPair {
    z: f32,
    n: vec2<f32>,
}

// flocking.rs: sigma_pair (||z||_σ and σ_ε(z), sharing their root).
fn sigma_pair(eps: f32, z: vec2<f32>) -> SigmaPair {
    let s = norm2(z);
    let root = sqrt(1.0 + eps * s);
    return SigmaPair(s / (root + 1.0), vec2<f32>(z.x / root, z.y / root));
}

// flocking.rs: sigma_1.
fn sigma_1(z: f32) -> f32 {
    return z / sqrt(1.0 + z * z);
}

// flocking.rs: sigma_1_vec.
fn sigma_1_vec(z: vec2<f32>) -> vec2<f32> {
    let root = sqrt(1.0 + norm2(z));
    return vec2<f32>(z.x / root, z.y / root);
}

// flocking.rs: sin_quarter_turn (Horner in x^2, written out so that no loop counts against
// llvmpipe's budget).
fn sin_quarter_turn(x: f32) -> f32 {
    let x2 = x * x;
    var p = SIN_QUARTER[0];
    p = p * x2 + SIN_QUARTER[1];
    p = p * x2 + SIN_QUARTER[2];
    p = p * x2 + SIN_QUARTER[3];
    p = p * x2 + SIN_QUARTER[4];
    p = p * x2 + SIN_QUARTER[5];
    p = p * x2 + SIN_QUARTER[6];
    p = p * x2 + SIN_QUARTER[7];
    p = p * x2 + SIN_QUARTER[8];
    p = p * x2 + SIN_QUARTER[9];
    p = p * x2 + SIN_QUARTER[10];
    return x + x * x2 * p;
}

// flocking.rs: bump (ρ_h with its constant k = π / (2 (1 - h))).
fn bump(h: f32, k: f32, z: f32) -> f32 {
    var x = (1.0 - z) * k;
    if 0.0 > x {
        x = 0.0;
    }
    if QUARTER_TURN < x {
        x = QUARTER_TURN;
    }
    let s = sin_quarter_turn(x);
    if z < h {
        return 1.0;
    }
    if z >= 1.0 {
        return 0.0;
    }
    return s * s;
}

// flocking.rs: phi (the uneven sigmoid).
fn phi(z: f32) -> f32 {
    return params.fl_half_sum_ab * sigma_1(z + params.fl_c) + params.fl_half_diff_ab;
}

// flocking.rs: adjacency (a_ij of the σ-norm z).
fn adjacency(z: f32) -> f32 {
    return bump(params.fl_h_alpha, params.fl_k_alpha, z / params.fl_r_alpha);
}

// flocking.rs: obstacle_adjacency (b_ik of the σ-norm z).
fn obstacle_adjacency(z: f32) -> f32 {
    return bump(params.fl_h_beta, params.fl_k_beta, z / params.fl_d_beta);
}

struct BetaAgent {
    q_hat: vec2<f32>,
    p_hat: vec2<f32>,
}

// flocking.rs: beta_agent (the obstacle's boundary point nearest q and its velocity).
fn beta_agent(q: vec2<f32>, p: vec2<f32>, y: vec2<f32>, radius: f32) -> BetaAgent {
    let rel = q - y;
    let dist = norm(rel);
    let mu = radius / dist;
    let a = vec2<f32>(rel.x / dist, rel.y / dist);
    let q_hat = y + rel * mu;
    let p_hat = (p - a * dot2(a, p)) * mu;
    return BetaAgent(q_hat, p_hat);
}

// flocking.rs: gamma_term (the navigational feedback).
fn gamma_term(q: vec2<f32>, p: vec2<f32>, q_r: vec2<f32>, p_r: vec2<f32>) -> vec2<f32> {
    return -(sigma_1_vec(q - q_r) * params.fl_c1_gamma) - (p - p_r) * params.fl_c2_gamma;
}

// flocking.rs: flocking_control (u_i of Algorithm 3) over the swarm and obstacles as UAV i
// knows them.
fn flocking_control(i: u32, q_r: vec2<f32>, p_r: vec2<f32>) -> vec2<f32> {
    let qi = law_x(i);
    let pi = law_v(i);
    let eps = params.fl_epsilon;
    var grad_a = vec2<f32>(0.0, 0.0);
    var cons_a = vec2<f32>(0.0, 0.0);
    for (var j = 0u; j < params.n; j++) {
        if j == i {
            continue;
        }
        let sp = sigma_pair(eps, law_x(j) - qi);
        if sp.z >= params.fl_r_alpha {
            continue;
        }
        let a_ij = adjacency(sp.z);
        let phi_a = a_ij * phi(sp.z - params.fl_d_alpha);
        grad_a += sp.n * phi_a;
        cons_a += (law_v(j) - pi) * a_ij;
    }
    var grad_b = vec2<f32>(0.0, 0.0);
    var cons_b = vec2<f32>(0.0, 0.0);
    let n_obs = law_obstacle_count();
    for (var o = 0u; o < n_obs; o++) {
        let ob = law_obstacle(o);
        let ba = beta_agent(qi, pi, ob.center, ob.radius);
        let sp = sigma_pair(eps, ba.q_hat - qi);
        // Not within the range (NaN included: an obstacle at infinity is no beta-agent).
        if !(sp.z < params.fl_d_beta) {
            continue;
        }
        let b_ik = obstacle_adjacency(sp.z);
        let phi_b = b_ik * (sigma_1(sp.z - params.fl_d_beta) - 1.0);
        grad_b += sp.n * phi_b;
        cons_b += (ba.p_hat - pi) * b_ik;
    }
    let u_alpha = grad_a * params.fl_c1_alpha + cons_a * params.fl_c2_alpha;
    let u_beta = grad_b * params.fl_c1_beta + cons_b * params.fl_c2_beta;
    return u_alpha + u_beta + gamma_term(qi, pi, q_r, p_r);
}

// flocking.rs: Flocking::control (mode APF where an obstacle is within d' of the UAV).
fn flocking_law(i: u32) -> vec2<f32> {
    let xi = law_x(i);
    var near = false;
    let n_obs = law_obstacle_count();
    for (var o = 0u; o < n_obs; o++) {
        let ob = law_obstacle(o);
        let reach = ob.radius + params.fl_d_prime;
        if norm2(xi - ob.center) < reach * reach {
            near = true;
        }
    }
    if near {
        modes[i] = MODE_APF;
    } else {
        modes[i] = MODE_FREE;
    }
    return limit_command(flocking_control(i, scene.targets[i], vec2<f32>(0.0, 0.0)));
}
