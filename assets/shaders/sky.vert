#version 330
uniform mat4 inv_vp;
in vec2 in_pos;
out vec3 v_dir;
void main() {
    vec4 far = inv_vp * vec4(in_pos, 1.0, 1.0);
    vec4 near = inv_vp * vec4(in_pos, -1.0, 1.0);
    v_dir = far.xyz / far.w - near.xyz / near.w;
    gl_Position = vec4(in_pos, 1.0, 1.0);   // at the far plane
}
