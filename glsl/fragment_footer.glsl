
// Shadertoy's fragCoord starts at the bottom left, Vulkan's gl_FragCoord at the top left.
void main() {
    vec4 color;
    mainImage(color, vec2(gl_FragCoord.x, {{height}} - gl_FragCoord.y));
    sdfn_fragColor = color;
}
