
layout(local_size_x = {{local_size}}) in;
void main() {
{{main_body}}
}
