#version 330
// Tyre tracks (colour and alpha per vertex) or, with blob = 1, the soft
// shadow: rgba.xy is the corner's (u, v) and the alpha fades with radius.
uniform float blob;
in vec4 v_rgba;
out vec4 f_colour;
void main() {
    if (blob > 0.5) {
        float r = length(v_rgba.xy);
        f_colour = vec4(0.0, 0.0, 0.0, 0.45 * (1.0 - smoothstep(0.2, 1.0, r)));
    } else {
        f_colour = v_rgba;
    }
}
