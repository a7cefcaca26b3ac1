#version 330
uniform sampler2D tex;
in vec2 v_uv;
out vec4 f_colour;
void main() {
    f_colour = texture(tex, v_uv);
}
