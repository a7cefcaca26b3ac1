#version 330
// The course's terrain (world coordinates, Y up): a mesh whose normals are
// the surface's, so a slope is lit as one.
uniform mat4 mvp;
in vec3 in_pos;
in vec3 in_normal;
out vec3 v_world;
out vec3 v_normal;
void main() {
    v_world = in_pos;
    v_normal = in_normal;
    gl_Position = mvp * vec4(in_pos, 1.0);
}
