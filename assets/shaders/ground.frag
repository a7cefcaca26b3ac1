#version 330
// Mipmapped checker/grid (10 m texture tile) fading into the horizon colour
// with distance, so the far ground does not shimmer. The fade is mixed in
// sRGB: gamma-correct mixing (two pow per pixel) cost llvmpipe 2 ms a frame
// at 720p for a difference the eye does not see in a fade.
uniform sampler2D tex;
uniform vec3 eye;
uniform vec3 fog_colour;
in vec3 v_world;
out vec4 f_colour;
void main() {
    vec3 c = texture(tex, v_world.xz / 10.0).rgb * 0.977;
    float d = length(v_world - eye);
    float fog = clamp((d - 30.0) / 220.0, 0.0, 1.0);
    f_colour = vec4(mix(c, fog_colour, fog), 1.0);
}
