#version 330
// The sky's gradient is worked out per vertex of a screen grid and
// interpolated: a per-pixel gradient cost llvmpipe 14 ms a frame at 720p.
uniform mat4 inv_vp;
uniform vec3 zenith;
uniform vec3 horizon;
in vec2 in_pos;
out vec3 v_colour;
void main() {
    vec4 far = inv_vp * vec4(in_pos, 1.0, 1.0);
    vec4 near = inv_vp * vec4(in_pos, -1.0, 1.0);
    vec3 dir = normalize(far.xyz / far.w - near.xyz / near.w);
    float up = clamp(dir.y, 0.0, 1.0);
    vec3 c = mix(pow(horizon, vec3(2.2)), pow(zenith, vec3(2.2)), pow(up, 0.6));
    v_colour = pow(c, vec3(1.0 / 2.2));
    gl_Position = vec4(in_pos, 1.0, 1.0);   // at the far plane
}
