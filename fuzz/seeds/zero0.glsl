#define ZERO 0
float map(vec3 p) { return length(p) - 1.0; }
vec3 calcNormal(in vec3 pos)
{
    vec2 e = vec2(1.0, -1.0)*0.5773*0.0005;
    return normalize(e.xyy*map(pos + e.xyy) + e.yyx*map(pos + e.yyx) + e.yxy*map(pos + e.yxy) + e.xxx*map(pos + e.xxx));
}
vec3 n2(vec3 p){ vec3 n=vec3(0); for(int i=ZERO;i<4;i++){ vec3 e=0.5773*(2.0*vec3((((i+3)>>1)&1),((i>>1)&1),(i&1))-1.0); n+=e*map(p+0.001*e);} return normalize(n);}
void mainImage(out vec4 c, in vec2 f) { c = vec4(calcNormal(vec3(f, 1.0)), 1.0); }
