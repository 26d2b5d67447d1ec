" .dps scenario files of dps (Dev-PSchema)
autocmd BufRead,BufNewFile *.dps setfiletype dps
