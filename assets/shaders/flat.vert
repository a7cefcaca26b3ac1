#version 330
uniform mat4 mvp;
in vec3 in_pos;
in vec4 in_rgba;
out vec4 v_rgba;
void main() {
    v_rgba = in_rgba;
    gl_Position = mvp * vec4(in_pos, 1.0);
}
