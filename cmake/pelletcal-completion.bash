# bash completion for pelletcal: commands, then the chosen command's options as its --help
# lists them (so the completion always matches the installed program), then file names.
_pelletcal() {
  local cur="${COMP_WORDS[COMP_CWORD]}" prog="${COMP_WORDS[0]}" command="" word
  for word in "${COMP_WORDS[@]:1:COMP_CWORD-1}"; do
    case "$word" in -*) ;; *) command="$word"; break ;; esac
  done
  if [[ -z "$command" ]]; then
    local commands
    commands=$("$prog" --help 2>/dev/null | sed -n '/^[Ss][Uu][Bb][Cc][Oo][Mm][Mm][Aa][Nn][Dd][Ss]:/,$p' |
               sed -n 's/^  \([a-z][a-z0-9_-]*\) .*/\1/p')
    COMPREPLY=($(compgen -W "$commands --help --version" -- "$cur"))
    return
  fi
  if [[ "$cur" == -* ]]; then
    local options
    options=$("$prog" "$command" --help 2>/dev/null | grep -o -- '--[a-z][a-z0-9-]*' | sort -u)
    COMPREPLY=($(compgen -W "$options" -- "$cur"))
    return
  fi
  case "${COMP_WORDS[COMP_CWORD-1]}" in
    --format) COMPREPLY=($(compgen -W "table json csv md" -- "$cur")); return ;;
  esac
  COMPREPLY=($(compgen -f -- "$cur"))
}
complete -o filenames -F _pelletcal pelletcal
