#version 330
uniform mat4 mvp;
uniform mat4 model;
in vec3 in_pos;
out vec3 v_world;
void main() {
    v_world = (model * vec4(in_pos, 1.0)).xyz;
    gl_Position = mvp * vec4(in_pos, 1.0);
}
