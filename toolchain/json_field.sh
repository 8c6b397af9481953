# Sourced by the bench scripts. json_field FILE KEY prints KEY's value (a number, null or a bare
# word) from the first line of FILE that has it, and nothing if none has. learn writes one JSON
# object per line, so a line-wise match is enough and no JSON tool need be installed.
json_field() { sed -nE "s/.*\"$2\": \"?(null|[A-Za-z_-]+|-?[0-9.eE+-]+)\"?[,}].*/\1/;T;p;q" "$1"; }
