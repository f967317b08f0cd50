#define ZERO 0
float map(v p) { return 1.0; }
vec3 cal(in vec3 pos)
{
    vec2 e = vec2(1.0, -1.0)*0.57005;
    return (e.xyy*map(pos + e.xyy) + e.yyx*map(pos+ e.yyx) + e.yxy*map(pos + e.yxy) + e.x*map(pos + e.xxx));
}

