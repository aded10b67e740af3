ball: [
  {position: *a}
%YAML 9
---
- !!binary "@@"
