out vec4 sdfn_fragColor;


// WebGL's gl_FragCoord starts at the bottom left, as Shadertoy's fragCoord does.
void main() {
    vec4 color;
    mainImage(color, gl_FragCoord.xy);
    sdfn_fragColor = color;
}
