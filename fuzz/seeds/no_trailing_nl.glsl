float map(vec3 p) { return length(p) - 1.0; }
void mainImage(out vec4 c, in vec2 f) { c = vec4(calcNormal(vec3(f, 1.0)), 1.0); }
vec3 calcNormal(in vec3 pos)
{
    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) + e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));
}